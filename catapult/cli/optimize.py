"""``catapult optimize``: optimise the launch profile, export it, verify it by simulation, plot it; or sweep.

::

    catapult optimize [--config FILE] [--target-speed V] [--objective SPEC] [--transcription NAME]
                      [--solver ipopt|fatrop|sqp] [-N N] [--degree D] [--min-gap-m H] [--max-gap-m H]
                      [--release within|at_end] [--model rigid|two-body]
                      [--out DIR] [--json] [--sweep SPEC [--workers K | --scheduler ADDRESS]]
                      [--no-figures] [--no-verify | --verified-bounds [--refine [ROUNDS]]] [--progress | --no-progress]
                      [--robust K --uncertainty FILE [--seed S] [--robust-samples M] [--risk R]]

``--objective`` is ``NAME`` or ``NAME=WEIGHT,NAME=WEIGHT`` (names of :class:`~.problem.Objective`);
``--sweep`` is ``target_speed=START:STOP:COUNT[,powered_length=START:STOP:COUNT]`` (without lengths: the
configured ``track.powered_length_m`` alone), solved in increasing speed, each point warm-started from its lower
neighbour, a point the solver cannot reach stopped at an iteration budget (:mod:`.sweep`); with ``--workers K``
or ``--scheduler ADDRESS`` its powered lengths are
solved on Dask, one per task (:func:`catapult.studies.sweeps.sweep_on_dask`).
Into ``--out`` go ``profile.json`` (``catapult-profile/1``, read by
``catapult simulate --profile``), ``summary.json`` and the figures ``launch_time`` and ``launch_position``
(PNG and SVG); a sweep writes ``sweep.json``, ``sweep.txt`` and the figure ``sweep``. The folder holds exactly
one run (staged, then moved into place, :mod:`catapult.cli.outputs`); it is checked before anything is solved.
Without ``--out`` it is :data:`DEFAULT_OUT`, except under ``--json``: then nothing is written to disk.

``--model two-body`` plans the powered phase on the two-body model (the UAV on its compliant hook,
``two_body_ode``; :attr:`~catapult.optimal_control.problem.LaunchProblem.model`): the hook-force bound holds on
the hook's dynamic force, the transcription is Radau collocation with IPOPT unless ``--transcription`` says
otherwise (RK4 multiple shooting then takes the steps per interval the hook's 83 Hz mode needs,
:func:`~catapult.optimal_control.stability.stable_steps`), and the verification flies the two-body model too.

Unless ``--no-verify``, the optimum is simulated as planned (thrust and braking, CVODES) and every path bound of
both phases checked in simulation (:meth:`~catapult.optimal_control.result.OptimalLaunch.verify`): the reply's
``verification`` lists the ``violations``, the bounds the simulation exceeds by more than
:data:`~catapult.optimal_control.result.VERIFIED_TOLERANCE` (0.05 %), and ``verified`` says whether there are
none. Only ``--verified-bounds`` makes a violation an error: one line per violated bound on stderr and exit 1.
``--refine [ROUNDS]`` (with ``--verified-bounds``) re-solves until the bounds hold, tightening the violated gap
bounds or doubling ``N`` (:meth:`~catapult.optimal_control.optimizer.LaunchOptimizer.solve_verified`), each round
reported on stderr (progress) and in ``refinement``; the exit code is that of the last round's verification.

``--robust K --uncertainty FILE`` optimises one thrust command for K scenarios, the nominal configuration and
``K - 1`` samples of the file's ``[uncertainty]`` table drawn with ``--seed``
(:func:`catapult.optimal_control.robust.solve_robust`, :func:`catapult.studies.robust.draw_scenarios`); the reply's
``robust`` object holds every scenario's release, gaps and peak and ``price_of_robustness`` (the nominal peak
acceleration and objective of the robust command against the nominal-only optimum's). Unless ``--no-verify``,
the command is flown open loop on ``--robust-samples`` fresh samples (another seed) and the launches violating a
bound counted against ``--risk`` (``robust_verification``, :func:`catapult.studies.robust.verify_robust`; with
``--verified-bounds`` a count above the risk exits 1). ``profile.json`` is then the shared command.

Exit codes (:class:`catapult.errors.ExitCode`): 0 success (for a sweep: every reachable point solved, the points
above the release speed bound of their length recorded as unreachable, the table and a line on stderr saying so);
1 the target is above the reachable bound, the solver failed, a point of a sweep below its bound was not solved
(over its iteration budget, failed or skipped: the table says why) or no point of a sweep is reachable, or with
``--verified-bounds`` a path bound is violated in simulation (the files are still written); 2 bad
input (configuration, option, output folder), refused before solving, the message naming the flag or field,
the value and what was expected. With ``--json`` stdout carries exactly one JSON object (on an error
``{"error": MESSAGE, "exit_code": CODE, ...}``); everything else goes to stderr, progress only with
``--progress``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from catapult.cli.arguments import add_command, add_config_option, add_progress_option
from catapult.cli.outputs import check_output_folder, run_folder
from catapult.cli.terminal import Progress, format_value, raise_if_interrupted, stdout_to_stderr
from catapult.contract.atomic import write_text_atomic
from catapult.errors import ExitCode, UsageError
from catapult.model.parameters import CatapultConfig, load_config
from catapult.optimal_control.errors import InfeasibleTarget, ProblemError
from catapult.optimal_control.optimizer import DEFAULT_MAX_ROUNDS, DEFAULT_N, check_start, check_target
from catapult.optimal_control.problem import (
    DEFAULT_MAX_GAP_M,
    DEFAULT_MIN_GAP_M,
    DEFAULT_OBJECTIVE,
    LaunchProblem,
    Objective,
    ReleasePosition,
)
from catapult.optimal_control.progress import reporting_iterations
from catapult.optimal_control.result import VERIFIED_TOLERANCE
from catapult.optimal_control.robust import DEFAULT_SCENARIOS
from catapult.optimal_control.solver import Solver, SolverChoice
from catapult.optimal_control.transcription import Transcription, TranscriptionChoice
from catapult.simulate.options import AttachmentModel
from catapult.studies.robust import DEFAULT_RISK

__all__ = ["DEFAULT_OUT", "MAX_N", "main", "parse_objective", "register", "run"]

#: Output folder without ``--out`` (none under ``--json``).
DEFAULT_OUT = Path("out/optimize")

#: Largest ``-N`` accepted: the cost of a solve grows faster than N, and beyond this a solve takes many minutes
#: and gigabytes on a small machine (figures in ``benchmarks/README.md``).
MAX_N = 2000
#: Memory of one decision variable [B] (IPOPT with MUMPS, Radau degree 3, from ``/usr/bin/time`` at N = 50, 200
#: and 400): used only for the estimate in the message that refuses a huge ``-N``.
_BYTES_PER_VARIABLE = 13.4e3


def _number(kind: Callable[[str], Any], what: str, low: float | None = None, high: float | None = None,
            low_open: bool = False) -> Callable[[str], Any]:
    """An argparse ``type`` that refuses, naming the value, what is not a ``kind`` in the range."""
    def convert(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if isinstance(value, float) and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text} is not finite: expected {what}")
        if low is not None and (value <= low if low_open else value < low):
            raise argparse.ArgumentTypeError(f"{text}: expected {what} {'>' if low_open else '>='} {low:g}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{text}: expected {what} <= {high:g}")
        return value
    return convert


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``optimize`` sub-command to ``subparsers``; its ``func`` returns the exit code.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``catapult`` command's sub-parsers.
    """
    parser = add_command(
        subparsers, "optimize",
        "optimise the motor thrust profile of the launch (IPOPT, fatrop or an SQP), export and verify it",
        "Optimise the launch: the thrust profile of the powered phase (6-DOF cart and UAV) and the braking of the "
        "cart alone, subject to the release speed, the track, the motor's force, power and slew limits, the gaps, "
        "the hook and the UAV's acceleration limit.", run)
    add_config_option(parser)
    parser.add_argument("--target-speed", type=_number(float, "a release speed in m/s", 0.0, low_open=True),
                        metavar="V", help="release speed [m/s] (default: launch.release_speed_mps)")
    parser.add_argument("--objective", metavar="SPEC",
                        help="NAME or NAME=WEIGHT,... with NAME in " + ", ".join(o.value for o in Objective)
                             + " (default: " + ",".join(f"{o.value}={w:g}" for o, w in DEFAULT_OBJECTIVE.items())
                             + ")")
    parser.add_argument("--transcription", choices=[t.value for t in TranscriptionChoice], default=None,
                        help=f"transcription (default: {TranscriptionChoice.MULTIPLE_SHOOTING.value}, RK4; with "
                             f"--model two-body {TranscriptionChoice.RADAU.value})")
    parser.add_argument("--solver", choices=[s.value for s in SolverChoice], default=None,
                        help="NLP solver (default: sqp for multiple-shooting, ipopt for the others)")
    parser.add_argument("-N", type=_number(int, "an integer number of intervals", 2), default=DEFAULT_N, metavar="N",
                        help=f"intervals of the powered phase, 2 to {MAX_N} (default: {DEFAULT_N})")
    parser.add_argument("--degree", type=_number(int, "an integer collocation degree", 1, 9), default=3,
                        metavar="D", help="collocation degree, 1 to 9 (default: %(default)s)")
    parser.add_argument("--min-gap-m", type=_number(float, "a gap in metres", 0.0), metavar="H",
                        help=f"smallest gap [m], >= 0 (default: {DEFAULT_MIN_GAP_M:g})")
    parser.add_argument("--max-gap-m", type=_number(float, "a gap in metres", 0.0, low_open=True), metavar="H",
                        help=f"largest gap [m] (default: {DEFAULT_MAX_GAP_M:g})")
    parser.add_argument("--release", choices=[r.value for r in ReleasePosition], default=ReleasePosition.WITHIN.value,
                        help="release anywhere in the powered section (default) or at its end")
    parser.add_argument("--model", choices=[m.value for m in AttachmentModel], default=AttachmentModel.RIGID.value,
                        help="the powered phase's dynamics: cart and UAV as one rigid body, or two bodies on the "
                             "compliant hook, the hook-force bound on its dynamic force (default: %(default)s)")
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help=f"output folder, replaced as a whole (default: {DEFAULT_OUT}; with --json nothing is "
                             "written without --out)")
    parser.add_argument("--json", action="store_true", help="print one JSON object with the results on stdout")
    parser.add_argument("--sweep", metavar="SPEC",
                        help="target_speed=START:STOP:COUNT[,powered_length=START:STOP:COUNT]: trade-off table "
                             "(without powered_length: the configured length only)")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, metavar="K",
                        help="with --sweep: solve the powered lengths on K local Dask worker processes")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help="with --sweep: solve the powered lengths on an existing Dask scheduler, tcp://HOST:PORT")
    parser.add_argument("--no-figures", action="store_true", help="write no figures")
    parser.add_argument("--no-verify", action="store_true", help="do not simulate the optimised profile")
    parser.add_argument("--verified-bounds", action="store_true",
                        help="exit 1 when a path bound is beyond its bound in simulation by more than "
                             f"{VERIFIED_TOLERANCE * 100:g} %% (one line per bound on stderr); without it the "
                             "violations are only reported")
    parser.add_argument("--refine", type=_number(int, "an integer number of rounds", 1), nargs="?",
                        const=DEFAULT_MAX_ROUNDS, metavar="ROUNDS",
                        help="with --verified-bounds: re-solve until every path bound holds in simulation, "
                             "tightening the violated gap bounds or doubling N, at most ROUNDS times "
                             f"(default: {DEFAULT_MAX_ROUNDS})")
    robust = parser.add_argument_group("robust profile (one command for K sampled scenarios)")
    robust.add_argument("--robust", type=_number(int, "an integer number of scenarios", 1), metavar="K",
                        help="optimise one thrust command for K scenarios: the nominal and K - 1 samples of "
                             f"--uncertainty (suggested: {DEFAULT_SCENARIOS})")
    robust.add_argument("--uncertainty", type=Path, metavar="FILE",
                        help="with --robust: the study file whose [uncertainty] table the scenarios are drawn from")
    robust.add_argument("--seed", type=_number(int, "an integer seed", 0), default=0, metavar="S",
                        help="with --robust: the scenarios' seed (default: %(default)s; the verification uses S + 1)")
    robust.add_argument("--robust-samples", type=_number(int, "an integer number of launches", 1), default=1000,
                        metavar="M", help="with --robust: fresh launches the command is verified on (default: "
                                          "%(default)s)")
    robust.add_argument("--risk", type=_number(float, "a probability", 0.0, 1.0, low_open=True),
                        default=DEFAULT_RISK, metavar="R",
                        help="with --robust: accepted share of verification launches violating a bound (default: "
                             "%(default).4g)")
    add_progress_option(parser)
    return parser


def parse_objective(spec: str | None) -> dict[str, float]:
    """``"NAME"`` or ``"NAME=WEIGHT,..."`` as ``{NAME: WEIGHT}`` (:data:`DEFAULT_OBJECTIVE` for None).

    Only the syntax is read here: the names and weights are validated once, by :class:`LaunchProblem`
    (terms of :class:`Objective`, finite weights >= 0, at least one > 0).

    Parameters
    ----------
    spec : str or None
        The ``--objective`` value.

    Raises
    ------
    ProblemError
        A term given twice or a weight that is not a number, naming the flag and the item.
    """
    if spec is None:
        return {term.value: weight for term, weight in DEFAULT_OBJECTIVE.items()}
    weights: dict[str, float] = {}
    for item in (s.strip() for s in spec.split(",")):
        name, sep, text = (part.strip() for part in item.partition("="))
        if name in weights:
            raise ProblemError(f"--objective '{spec}' names {name} twice: expected each term once",
                               field="--objective")
        try:
            weights[name] = float(text) if sep else 1.0
        except ValueError:
            raise ProblemError(f"--objective item '{item}': expected NAME[=WEIGHT] with WEIGHT a number",
                               field="--objective") from None
    return weights


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item") and not isinstance(value, str):
        return _plain(value.item())
    return value


def _problem(args: argparse.Namespace, config: CatapultConfig) -> LaunchProblem:
    options: dict[str, Any] = {"objective": parse_objective(args.objective), "release": args.release,
                               "model": args.model}
    low = DEFAULT_MIN_GAP_M if args.min_gap_m is None else args.min_gap_m
    high = DEFAULT_MAX_GAP_M if args.max_gap_m is None else args.max_gap_m
    if not low < high:
        if args.min_gap_m is not None:
            other = f"--max-gap-m = {high:g} m" + (" (its default)" if args.max_gap_m is None else "")
            raise UsageError(f"--min-gap-m {low:g}: expected a gap below {other}", field="--min-gap-m")
        raise UsageError(f"--max-gap-m {high:g}: expected a gap above --min-gap-m = {low:g} m (its default)",
                         field="--max-gap-m")
    if args.min_gap_m is not None:
        options["min_gap_m"] = args.min_gap_m
    if args.max_gap_m is not None:
        options["max_gap_m"] = args.max_gap_m
    try:
        return LaunchProblem(config, target_speed_mps=args.target_speed, **options)
    except ProblemError as exc:
        flag = {"min_gap_m": "--min-gap-m", "max_gap_m": "--max-gap-m", "target_speed_mps": "--target-speed",
                "objective": "--objective"}
        if exc.field in flag:
            raise ProblemError(f"{flag[exc.field]}: {exc}", field=flag[exc.field]) from None
        raise


def _solver(args: argparse.Namespace) -> Solver:
    """``--solver``, or the default for ``--transcription``
    (:func:`~catapult.optimal_control.optimizer.default_solver`)."""
    from catapult.optimal_control.optimizer import make_solver

    return make_solver(args.solver, TranscriptionChoice(args.transcription).make(2))


def _transcription(args: argparse.Namespace, problem: LaunchProblem) -> Transcription:
    """``--transcription`` with ``-N`` and ``--degree``; RK4 multiple shooting on the two-body model with the
    steps per interval its hook's mode needs (:func:`~catapult.optimal_control.optimizer.make_transcription`)."""
    from catapult.optimal_control.optimizer import make_transcription

    if args.transcription == TranscriptionChoice.MULTIPLE_SHOOTING.value:
        return make_transcription(args.transcription, args.N, problem)
    return TranscriptionChoice(args.transcription).make(args.N, degree=args.degree)


def _check_size(args: argparse.Namespace) -> None:
    """Refuse a ``-N`` above :data:`MAX_N`, with an estimate of the problem's size (before building anything)."""
    if args.N <= MAX_N:
        return
    from catapult.optimal_control.nlp import LaunchNLP

    reference = min(100, MAX_N)
    transcription = TranscriptionChoice(args.transcription).make(reference, degree=args.degree)
    assembled = _solver(args).assembles_derivatives  # fatrop's NLP keeps every node's own state
    variables = LaunchNLP(LaunchProblem(), transcription, assembled=assembled).n_w * args.N / reference
    raise UsageError(f"-N {args.N}: expected at most {MAX_N} intervals; this would be about {variables:.2g} "
                     f"decision variables (N = {reference} has {variables * reference / args.N:.0f}) and about "
                     f"{variables * _BYTES_PER_VARIABLE / 1e9:.2g} GB of memory", field="-N")


def _out(args: argparse.Namespace) -> Path | None:
    """The output folder: ``--out``, else :data:`DEFAULT_OUT`, except under ``--json`` (nothing written)."""
    return args.out if args.out is not None else (None if args.json else DEFAULT_OUT)


def _relocated(paths: Sequence[Path], stage: Path, out: Path) -> list[str]:
    return [str(out / Path(p).relative_to(stage)) for p in paths]


def _optimize(args: argparse.Namespace, problem: LaunchProblem, solver: Solver, progress: Progress
              ) -> tuple[int, dict[str, Any]]:
    from catapult.optimal_control.optimizer import LaunchOptimizer

    try:
        check_target(problem)
    except InfeasibleTarget as exc:
        raise (exc.from_source("--target-speed") if args.target_speed is not None else exc) from None
    try:
        check_start(problem)
    except ProblemError as exc:
        flag = {"min_gap_m": "--min-gap-m", "max_gap_m": "--max-gap-m"}[exc.field]
        raise ProblemError(f"{flag}: {exc}", field=flag) from None
    transcription = _transcription(args, problem)
    progress(f"building the NLP: {transcription.describe()}")
    with _flag_of_n():
        optimizer = LaunchOptimizer(problem, transcription, solver)
    progress(f"solving with {solver.describe()}")
    refinement = None
    with reporting_iterations(progress):
        if args.refine is not None:
            verified = optimizer.solve_verified(max_rounds=args.refine,
                                                on_round=lambda r: progress(r.describe()))
            result, check, refinement = verified.result, verified.verification, verified.rounds
        else:
            result = optimizer.solve()
    progress(f"{result.status} after {result.stats.iterations} iterations, {result.stats.solve_time_s:.1f} s")
    reply: dict[str, Any] = result.summary()
    code = ExitCode.OK
    if not args.no_verify:
        if refinement is None:
            progress("verifying: simulating the optimised profile")
            check = result.verify()
        violations = check.violations(VERIFIED_TOLERANCE)
        reply["verification"] = {
            "integrator": check.integrator, "release_speed_mps": check.release_speed_mps,
            "release_speed_mismatch_mps": check.release_speed_mismatch_mps,
            "release_time_s": check.release_time_s, "min_gap_m": check.min_gap_m, "outcome": check.outcome,
            "tolerance": VERIFIED_TOLERANCE, "violations": [c.to_dict() for c in violations]}
        reply["verified"] = not violations
        if refinement is not None:
            reply["refinement"] = [r.to_dict() for r in refinement]
        if args.verified_bounds and violations:
            for c in violations:
                print(f"catapult optimize: verified bound violated: {c.describe()} (tolerance "
                      f"{VERIFIED_TOLERANCE * 100:g} %)", file=sys.stderr)
            code = ExitCode.REFUSED
    reply["files"] = []
    out = _out(args)
    if out is None:
        return code, reply
    with run_folder(out, "catapult optimize") as stage:
        written = [result.save_profile(stage / "profile.json")]
        if not args.no_figures:
            from catapult.optimal_control.plots import save_launch_figures

            progress("drawing the figures")
            written += save_launch_figures(result, stage)
        written.append(stage / "summary.json")
        reply["files"] = _relocated(written, stage, out)
        write_text_atomic(stage / "summary.json", json.dumps(_plain(reply), indent=1, allow_nan=False) + "\n")
    return code, reply


def _check_verification_flags(args: argparse.Namespace) -> None:
    """Refuse ``--verified-bounds`` and ``--refine`` where they cannot apply (before any work)."""
    if args.refine is not None and not args.verified_bounds:
        raise UsageError(f"--refine {args.refine}: refines until the verified bounds hold; expected it together "
                         "with --verified-bounds", field="--refine")
    flag = "--refine" if args.refine is not None else "--verified-bounds"
    if args.verified_bounds and args.no_verify:
        raise UsageError(f"{flag}: checks the bounds by simulating the optimum; expected it without --no-verify",
                         field=flag)
    if args.verified_bounds and args.sweep is not None:
        raise UsageError(f"{flag}: verifies a single optimisation; a --sweep does not simulate its points",
                         field=flag)
    if args.robust is None:
        if args.uncertainty is not None:
            raise UsageError(f"--uncertainty {args.uncertainty}: draws the scenarios of a robust profile; expected it "
                             "together with --robust K", field="--uncertainty")
        return
    if args.uncertainty is None:
        raise UsageError(f"--robust {args.robust}: expected --uncertainty FILE, the [uncertainty] table the "
                         "scenarios are drawn from", field="--uncertainty")
    for given, name in ((args.sweep, "--sweep"), (args.refine, "--refine")):
        if given is not None:
            raise UsageError(f"{name}: not with --robust (one robust command is optimised and verified by Monte "
                             "Carlo)", field=name)
    if args.solver not in (None, SolverChoice.IPOPT.value):
        raise UsageError(f"--solver {args.solver}: the robust problem's scenarios are coupled, which breaks the stage "
                         "structure the SQP and fatrop need: expected ipopt", field="--solver")


@contextlib.contextmanager
def _flag_of_n() -> Iterator[None]:
    """A :class:`ProblemError` about ``N`` (an RK4 mesh too coarse for the levitation's modes) named by its flag."""
    try:
        yield
    except ProblemError as exc:
        if exc.field != "N":
            raise
        raise ProblemError(f"-N: {exc}", field="-N") from None


def _sweep(args: argparse.Namespace, problem: LaunchProblem, solver: Solver, progress: Progress
           ) -> tuple[int, dict[str, Any]]:
    from catapult.optimal_control.sweep import INFEASIBLE_TARGET, SweepPoint, parse_sweep_spec, sweep

    spec = parse_sweep_spec(args.sweep)
    if "target_speeds" not in spec:
        raise ProblemError(f"--sweep '{args.sweep}': expected a target_speed=START:STOP:COUNT item", field="--sweep")
    transcription = _transcription(args, problem)

    def report(done: int, total: int, point: SweepPoint) -> None:
        raise_if_interrupted()  # the solver turns Ctrl-C into a failed point: stop the sweep there
        progress(f"sweep point {done}/{total}: L = {point.powered_length_m:g} m, {point.target_speed_mps:g} m/s: "
                 f"{point.status}" + (f", peak {point.peak_accel_g:.3f} g" if point.success else "")
                 + f" ({point.iterations} iterations, {point.solve_time_s:.1f} s)")

    options = {"objective": dict(problem.objective), "transcription": transcription, "solver": solver,
               "min_gap_m": problem.min_gap_m, "max_gap_m": problem.max_gap_m, "release": problem.release,
               "model": problem.model}
    if args.workers is not None or args.scheduler is not None:
        # One powered length per Dask task, warm starts chained along the speeds inside it (catapult.studies).
        from catapult.studies.sweeps import sweep_on_dask

        progress(f"solving the sweep on Dask, one powered length per task: {transcription.describe()}")
        with _flag_of_n():
            result = sweep_on_dask(problem.config, target_speeds=spec["target_speeds"],
                                   powered_lengths=spec.get("powered_lengths"), workers=args.workers,
                                   scheduler=args.scheduler, **options)
    else:
        progress(f"building the NLP: {transcription.describe()}")
        with _flag_of_n():
            result = sweep(problem.config, target_speeds=spec["target_speeds"],
                           powered_lengths=spec.get("powered_lengths"), on_point=report, **options)
    table = result.table()
    reply = {**result.to_dict(), "files": []}
    out = _out(args)
    if out is not None:
        with run_folder(out, "catapult optimize --sweep") as stage:
            write_text_atomic(stage / "sweep.txt", table)
            files = [stage / "sweep.txt", stage / "sweep.json"]
            if not args.no_figures:
                from catapult.optimal_control.plots import save_figure, sweep_figure

                files += save_figure(sweep_figure(result, problem.config.uav.max_longitudinal_accel_g),
                                     stage / "sweep")
            reply["files"] = _relocated(files, stage, out)
            write_text_atomic(stage / "sweep.json", json.dumps(_plain(reply), indent=1, allow_nan=False) + "\n")
    print(table, end="", file=sys.stderr if args.json else sys.stdout)
    unreachable = sum(p.status == INFEASIBLE_TARGET for p in result.points)
    unsolved = sum(not p.success for p in result.points) - unreachable
    if unreachable:
        print(f"catapult optimize: {unreachable} of {len(result.points)} sweep points above the release speed bound "
              "of their length, unreachable (the table says why)", file=sys.stderr)
    if unsolved:
        print(f"catapult optimize: {unsolved} of {len(result.points)} sweep points not solved (the table says why)",
              file=sys.stderr)
    solved = sum(p.success for p in result.points)
    if not solved:  # every point unreachable: nothing was optimised, as for one unreachable target
        print("catapult optimize: no sweep point was solved", file=sys.stderr)
    return (ExitCode.REFUSED if unsolved or not solved else ExitCode.OK), reply


def _robust(args: argparse.Namespace, study: Any, problem: LaunchProblem, progress: Progress
            ) -> tuple[int, dict[str, Any]]:
    """``--robust K``: draw the scenarios, solve the robust problem, verify the command on fresh samples."""
    from catapult.optimal_control.robust import solve_robust
    from catapult.studies.robust import draw_scenarios, verify_robust

    scenarios = draw_scenarios(study, args.robust, args.seed)
    transcription = TranscriptionChoice(args.transcription).make(args.N, degree=args.degree)
    progress(f"solving the robust problem: {args.robust} scenarios, {transcription.describe()}, ipopt")
    with _flag_of_n(), reporting_iterations(progress):
        robust = solve_robust(problem, scenarios, transcription=transcription)
    progress(f"{robust.stats.return_status} after {robust.stats.iterations} iterations, "
             f"{robust.stats.solve_time_s:.1f} s")
    reply: dict[str, Any] = {"robust": robust.summary(), "nominal_only": robust.nominal.summary()}
    code = ExitCode.OK
    if not args.no_verify:
        progress(f"verifying: the command open loop on {args.robust_samples} fresh samples (seed {args.seed + 1})")
        check = verify_robust(robust, study, args.robust_samples, args.seed + 1, risk=args.risk,
                              progress=args.progress is True)
        reply["robust_verification"] = check.summary()
        if args.verified_bounds and not check.passed:
            print(f"catapult optimize: robust command violated a bound in {check.violations} of {check.samples} "
                  f"launches, above the risk {check.risk:.4g}", file=sys.stderr)
            code = ExitCode.REFUSED
    reply["files"] = []
    out = _out(args)
    if out is not None:
        with run_folder(out, "catapult optimize") as stage:
            written = [robust.profile_table().save(stage / "profile.json"), stage / "summary.json"]
            reply["files"] = _relocated(written, stage, out)
            write_text_atomic(stage / "summary.json", json.dumps(_plain(reply), indent=1, allow_nan=False) + "\n")
    return code, reply


def _print_robust(reply: dict[str, Any]) -> None:
    robust, width = reply["robust"], 28
    for key in ("scenarios", "status", "iterations", "solve_time_s", "end_time_s", "speeds_at_end_mps",
                "positions_at_end_m", "min_gaps_m", "peaks_accel_mps2", "force_factors"):
        print(f"{key:{width}s} {format_value(key, robust[key])}")
    for key, value in robust["price_of_robustness"].items():
        print(f"{key:{width}s} {format_value(key, value)}")
    if "robust_verification" in reply:
        check = reply["robust_verification"]
        print(f"{'robust_verification':{width}s} {check['violations']} of {check['samples']} launches violate a bound "
              f"(rate {check['rate']:.4g}, Wilson 95 % {check['wilson_ci95'][0]:.4g} to {check['wilson_ci95'][1]:.4g}, "
              f"risk {check['risk']:.4g}: {'passed' if check['passed'] else 'FAILED'}); by bound "
              f"{format_value('by_bound', check['by_bound'])}; UAV free-flight failures after the release "
              f"{format_value('uav_failures', check['uav_failures']) or 'none'}")
    for path in reply.get("files", []):
        print(f"wrote {path}")


def _print_human(reply: dict[str, Any]) -> None:
    units = reply.get("objective_units", {})
    width = 28
    for key, value in reply.items():
        if key in ("objective_units", "files"):
            continue
        if key == "objective_terms":
            shown = ", ".join(f"{k} {v:.6g} {units.get(k, '')}".rstrip() for k, v in value.items())
        elif key == "objective":
            shown = f"{value:.6g} (weighted sum of the terms)"
        elif key == "verification":
            shown = ", ".join(f"{k} {format_value(k, v)}" for k, v in value.items() if k != "violations")
            shown += "".join(f"\n{'violation':{width}s} {c['message']}" for c in value["violations"])
        elif key == "refinement":
            shown = f"\n{'':{width}s} ".join(r["message"] for r in value) or "none needed"
        else:
            shown = format_value(key, value)
        print(f"{key:{width}s} {shown}")
    for path in reply.get("files", []):
        print(f"wrote {path}")


def run(args: argparse.Namespace) -> int:
    """Run ``catapult optimize`` with parsed ``args``; returns the exit code.

    Every input (options, configuration, output folder) is checked before the NLP is built; errors propagate
    (:func:`catapult.cli.main` turns them into exit codes and messages).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`register`'s parser.
    """
    _check_verification_flags(args)
    if args.transcription is None:  # the model's default (optimizer.make_transcription)
        args.transcription = (TranscriptionChoice.RADAU if args.model == AttachmentModel.TWO_BODY.value
                              else TranscriptionChoice.MULTIPLE_SHOOTING).value
    _check_size(args)
    if (out := _out(args)) is not None:
        check_output_folder(out, "--out", "catapult optimize")
    progress = Progress(args.progress if args.progress is not None else not args.json)
    with stdout_to_stderr() if args.json else contextlib.nullcontext():
        if args.sweep is None and (args.workers is not None or args.scheduler is not None):
            flag = "--workers" if args.workers is not None else "--scheduler"
            raise ProblemError(f"{flag}: distributes a --sweep; a single optimisation runs in-process", field=flag)
        if args.workers is not None or args.scheduler is not None:
            from catapult.studies.engine import check_scheduler, check_workers

            check_workers(args.workers)
            if args.scheduler is not None:
                check_scheduler(args.scheduler)  # before the sweep's progress says it started
        if args.robust is not None:
            from catapult.studies import load_study

            study = load_study(args.uncertainty, args.config)
            code, reply = _robust(args, study, _problem(args, study.config), progress)
        else:
            config = CatapultConfig() if args.config is None else load_config(args.config)
            problem = _problem(args, config)
            solver = _solver(args)
            if args.sweep is not None:
                code, reply = _sweep(args, problem, solver, progress)
            else:
                code, reply = _optimize(args, problem, solver, progress)
    if args.json:
        print(json.dumps(_plain(reply), allow_nan=False))
    elif args.robust is not None:
        _print_robust(reply)
    elif args.sweep is None:
        _print_human(reply)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """``catapult optimize`` on its own (``python -m catapult.cli.optimize ...``); returns the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after ``optimize`` (``sys.argv[1:]`` by default).
    """
    from catapult.cli import main as catapult_main

    return catapult_main(["optimize", *(argv if argv is not None else sys.argv[1:])])


if __name__ == "__main__":
    raise SystemExit(main())
