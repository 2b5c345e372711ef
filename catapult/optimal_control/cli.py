"""``catapult optimize``: optimise the launch profile, export it, verify it by simulation, plot it; or sweep.

::

    catapult optimize [--config FILE] [--target-speed V] [--objective SPEC] [--transcription NAME]
                      [--solver ipopt|fatrop] [-N N] [--degree D] [--min-gap-m H] [--max-gap-m H]
                      [--release within|at_end] [--out DIR] [--json] [--sweep SPEC] [--no-figures] [--no-verify]

``--objective`` is ``NAME`` or ``NAME=WEIGHT,NAME=WEIGHT`` (names of :class:`~.problem.Objective`);
``--sweep`` is ``target_speed=START:STOP:COUNT[,powered_length=START:STOP:COUNT]`` (without lengths: 1, 1.5
and 2 times ``track.powered_length_m``). Into ``--out`` go ``profile.json`` (``catapult-profile/1``, read by
``catapult simulate --profile``), ``summary.json`` and the figures ``launch_time`` and ``launch_position``
(PNG and SVG); a sweep writes ``sweep.json``, ``sweep.txt`` and the figure ``sweep``.

Exit codes (DESIGN.md): 0 success; 1 the target is above the reachable bound, the solver failed (or, for a
sweep, no point was solved); 2 bad input (configuration, option), the message naming the field, the value and
what was expected. With ``--json`` stdout carries exactly one JSON object (on an error
``{"error": MESSAGE, "exit_code": CODE}``); everything else goes to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from catapult._stdio import stdout_to_stderr
from catapult.parameters import CatapultConfig, ConfigError, load_config
from contract.atomic import write_text_atomic

from .errors import InfeasibleTarget, ProblemError, SolverFailed
from .optimizer import DEFAULT_N, check_target
from .problem import DEFAULT_OBJECTIVE, LaunchProblem, Objective, ReleasePosition
from .solver import Solver, SolverChoice
from .transcription import TranscriptionChoice

__all__ = ["main", "parse_objective", "register", "run"]

EXIT_OK, EXIT_PHYSICS, EXIT_INPUT = 0, 1, 2


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``optimize`` sub-command to ``subparsers``; its ``func`` returns the exit code.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``catapult`` command's sub-parsers.
    """
    parser = subparsers.add_parser(
        "optimize",
        help="optimise the motor thrust profile of the launch (IPOPT or fatrop), export and verify it",
        description="Optimise the launch: the thrust profile of the powered phase (6-DOF cart and UAV) and the "
                    "braking of the cart alone, subject to the release speed, the track, the motor's force, "
                    "power and slew limits, the gaps, the hook and the UAV's acceleration limit.",
    )
    parser.add_argument("--config", type=Path, metavar="FILE", help="TOML configuration (defaults when omitted)")
    parser.add_argument("--target-speed", type=float, metavar="V",
                        help="release speed [m/s] (default: launch.release_speed_mps)")
    parser.add_argument("--objective", metavar="SPEC",
                        help="NAME or NAME=WEIGHT,... with NAME in " + ", ".join(o.value for o in Objective)
                             + " (default: " + ",".join(f"{o.value}={w:g}" for o, w in DEFAULT_OBJECTIVE.items())
                             + ")")
    parser.add_argument("--transcription", choices=[t.value for t in TranscriptionChoice],
                        default=TranscriptionChoice.RADAU.value, help="transcription (default: radau)")
    parser.add_argument("--solver", choices=[s.value for s in SolverChoice], default=SolverChoice.IPOPT.value,
                        help="NLP solver (default: ipopt)")
    parser.add_argument("-N", type=int, default=DEFAULT_N, metavar="N",
                        help=f"intervals of the powered phase (default: {DEFAULT_N})")
    parser.add_argument("--degree", type=int, default=3, metavar="D", help="collocation degree (default: 3)")
    parser.add_argument("--min-gap-m", type=float, metavar="H", help="smallest gap [m] (default: 0.002)")
    parser.add_argument("--max-gap-m", type=float, metavar="H", help="largest gap [m] (default: 0.030)")
    parser.add_argument("--release", choices=[r.value for r in ReleasePosition], default=ReleasePosition.WITHIN.value,
                        help="release anywhere in the powered section (default) or at its end")
    parser.add_argument("--out", type=Path, default=Path("out/optimize"), metavar="DIR",
                        help="output folder (default: out/optimize)")
    parser.add_argument("--json", action="store_true", help="print one JSON object with the results on stdout")
    parser.add_argument("--sweep", metavar="SPEC",
                        help="target_speed=START:STOP:COUNT[,powered_length=START:STOP:COUNT]: trade-off table")
    parser.add_argument("--no-figures", action="store_true", help="write no figures")
    parser.add_argument("--no-verify", action="store_true", help="do not simulate the optimised profile")
    parser.set_defaults(func=run)
    return parser


def parse_objective(spec: str | None) -> dict[Objective, float]:
    """``"NAME"`` or ``"NAME=WEIGHT,..."`` as objective weights (:data:`DEFAULT_OBJECTIVE` for None).

    Parameters
    ----------
    spec : str or None
        The ``--objective`` value.

    Raises
    ------
    ProblemError
        Naming the item, its value and what was expected.
    """
    if spec is None:
        return dict(DEFAULT_OBJECTIVE)
    allowed = ", ".join(o.value for o in Objective)
    weights: dict[Objective, float] = {}
    for item in (s.strip() for s in spec.split(",")):
        name, sep, text = item.partition("=")
        try:
            term = Objective(name.strip())
        except ValueError:
            raise ProblemError(f"--objective item {item!r}: expected NAME[=WEIGHT] with NAME one of {allowed}",
                               field="objective") from None
        try:
            weight = float(text) if sep else 1.0
        except ValueError:
            raise ProblemError(f"--objective item {item!r}: expected a number as WEIGHT", field="objective") from None
        weights[term] = weight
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
    options: dict[str, Any] = {"objective": parse_objective(args.objective), "release": args.release}
    if args.min_gap_m is not None:
        options["min_gap_m"] = args.min_gap_m
    if args.max_gap_m is not None:
        options["max_gap_m"] = args.max_gap_m
    return LaunchProblem(config, target_speed_mps=args.target_speed, **options)


def _optimize(args: argparse.Namespace, problem: LaunchProblem, solver: Solver) -> tuple[int, dict[str, Any]]:
    from .optimizer import LaunchOptimizer

    check_target(problem)
    transcription = TranscriptionChoice(args.transcription).make(args.N, degree=args.degree)
    result = LaunchOptimizer(problem, transcription, solver).solve()
    out: Path = args.out
    written = [result.save_profile(out / "profile.json")]
    reply: dict[str, Any] = result.summary()
    if not args.no_verify:
        check = result.verify()
        reply["verification"] = {
            "integrator": check.integrator, "release_speed_mps": check.release_speed_mps,
            "release_speed_mismatch_mps": check.release_speed_mismatch_mps, "release_time_s": check.release_time_s,
            "min_gap_m": check.min_gap_m, "outcome": check.outcome}
    if not args.no_figures:
        from .plots import save_launch_figures

        written += save_launch_figures(result, out)
    reply["files"] = [str(p) for p in written]
    summary_path = out / "summary.json"
    reply["files"].append(str(summary_path))
    write_text_atomic(summary_path, json.dumps(_plain(reply), indent=1, allow_nan=False) + "\n")
    return EXIT_OK, reply


def _sweep(args: argparse.Namespace, problem: LaunchProblem, solver: Solver) -> tuple[int, dict[str, Any]]:
    from .sweep import parse_sweep_spec, sweep

    spec = parse_sweep_spec(args.sweep)
    if "target_speeds" not in spec:
        raise ProblemError(f"--sweep {args.sweep!r}: expected a target_speed=START:STOP:COUNT item", field="sweep")
    transcription = TranscriptionChoice(args.transcription).make(args.N, degree=args.degree)
    result = sweep(problem.config, target_speeds=spec["target_speeds"], powered_lengths=spec.get("powered_lengths"),
                   objective=dict(problem.objective), transcription=transcription, solver=solver,
                   min_gap_m=problem.min_gap_m, max_gap_m=problem.max_gap_m, release=problem.release)
    out: Path = args.out
    table = result.table()
    print(table, end="", file=sys.stderr if args.json else sys.stdout)
    write_text_atomic(out / "sweep.txt", table)
    reply = result.to_dict()
    files = [out / "sweep.txt", out / "sweep.json"]
    if not args.no_figures:
        from .plots import save_figure, sweep_figure

        files += save_figure(sweep_figure(result, problem.config.uav.max_longitudinal_accel_g), out / "sweep")
    reply["files"] = [str(p) for p in files]
    write_text_atomic(out / "sweep.json", json.dumps(_plain(reply), indent=1, allow_nan=False) + "\n")
    solved = sum(p.success for p in result.points)
    if solved == 0:
        print("catapult optimize: no point of the sweep was solved", file=sys.stderr)
    return (EXIT_OK if solved else EXIT_PHYSICS), reply


def _print_human(reply: dict[str, Any]) -> None:
    for key, value in reply.items():
        if key in ("objective_units", "files"):
            continue
        print(f"{key:28s} {value}")
    for path in reply.get("files", []):
        print(f"wrote {path}")


def run(args: argparse.Namespace) -> int:
    """Run ``catapult optimize`` with parsed ``args``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`register`'s parser.
    """
    reply: dict[str, Any] | None = None
    code = EXIT_OK
    with stdout_to_stderr() if args.json else contextlib.nullcontext():
        try:
            config = CatapultConfig() if args.config is None else load_config(args.config)
            problem = _problem(args, config)
            solver = Solver(choice=args.solver)
            code, reply = (_sweep if args.sweep else _optimize)(args, problem, solver)
        except (ConfigError, ProblemError, ValueError) as exc:
            print(f"catapult optimize: {exc}", file=sys.stderr)
            code, reply = EXIT_INPUT, {"error": str(exc), "exit_code": EXIT_INPUT}
        except (InfeasibleTarget, SolverFailed) as exc:
            print(f"catapult optimize: {exc}", file=sys.stderr)
            code, reply = EXIT_PHYSICS, {"error": str(exc), "exit_code": EXIT_PHYSICS}
            if isinstance(exc, InfeasibleTarget):
                reply.update(target_speed_mps=exc.target_speed_mps, bound_mps=exc.bound_mps)
            else:
                reply["status"] = exc.status
        except OSError as exc:
            print(f"catapult optimize: cannot write to --out {args.out}: {exc}", file=sys.stderr)
            code, reply = EXIT_INPUT, {"error": str(exc), "exit_code": EXIT_INPUT}
        else:
            if not args.json and not args.sweep:
                _print_human(reply)
    if args.json and reply is not None:
        print(json.dumps(_plain(reply), allow_nan=False))
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """``catapult optimize`` on its own (``python -m catapult.optimal_control.cli ...``); returns the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after ``optimize`` (``sys.argv[1:]`` by default).
    """
    parser = argparse.ArgumentParser(prog="catapult")
    register(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"))
    try:
        args = parser.parse_args(["optimize", *(argv if argv is not None else sys.argv[1:])])
    except SystemExit as exc:  # argparse exits 2 on bad options, 0 on --help
        return int(exc.code or 0)
    return int(args.func(args))


if __name__ == "__main__":
    raise SystemExit(main())
