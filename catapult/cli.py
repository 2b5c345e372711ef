"""Command line: ``catapult derive | simulate | optimize | montecarlo | demo`` (``catapult COMMAND --help``).

:func:`main` is the one place where errors become exit codes (:class:`catapult.errors.ExitCode`): a
:class:`~catapult.errors.CatapultInputError` exits 2 and any other :class:`~catapult.errors.CatapultError`
exits 1, each with one line on stderr (and, under ``--json``, ``{"error": MESSAGE, "exit_code": CODE, ...}``
on stdout); Ctrl-C exits 130 with one line; anything else is a bug and exits 3 with its traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from contract.atomic import stale_temporaries

from . import __version__
from ._outputs import check_writable_folder, run_folder
from ._stdio import HelpFormatter, InterruptWatch, Progress, format_value, print_summary
from .errors import EXIT_CODE_HELP, CatapultError, ExitCode, UsageError

__all__ = ["build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are :class:`UsageError` (so :func:`main` reports them like the rest)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see `{self.prog} --help`)")


def _cmd_derive(args: argparse.Namespace) -> int:
    # SymPy is imported only here, through the derivation's one entry point: the rest of the CLI runs without it.
    from derivation.command import checkout_generated_dir, derive

    checkout = checkout_generated_dir()
    if args.out is not None and args.check:  # --check only reads: a read-only folder is fine
        out_dir = Path(args.out)
        if out_dir.exists() and not out_dir.is_dir():
            raise UsageError(f"--out {out_dir} is a file: expected a folder", field="--out")
    elif args.out is not None:
        out_dir = check_writable_folder(args.out, "--out")
    elif checkout is not None:
        out_dir = checkout
    elif args.check:
        from .functions import generated_dir

        out_dir = generated_dir()
    else:
        raise UsageError("this is an installed package, not a source checkout: derive never writes into the "
                         "installed package; pass --out DIR to write the artifacts into DIR", field="--out")
    leftovers = stale_temporaries(out_dir)
    if not args.check:
        for path in leftovers:  # left by an interrupted derive: the files they were to replace are intact
            path.unlink(missing_ok=True)
    outcome = derive(latex=args.latex, check=args.check, out=out_dir, progress=Progress(enabled=True))
    print(outcome.report, end="")
    if args.check:
        problems = outcome.problems + [
            f"{p} is a temporary file left by an interrupted `catapult derive`: the next derive removes it"
            for p in leftovers]
        if problems:
            print("derive --check FAILED:", file=sys.stderr)
            for p in problems:
                print(f"  {p}", file=sys.stderr)
            return ExitCode.REFUSED
        print(outcome.summary)
        return ExitCode.OK
    print(outcome.summary)
    if leftovers:
        print(f"Removed {len(leftovers)} temporary file(s) left by an interrupted derive.")
    if checkout is not None and out_dir.resolve() == checkout.resolve():
        _prebuild_model_library()
    if outcome.problems:
        print("Unexplained discrepancies with the paper:", file=sys.stderr)
        for p in outcome.problems:
            print(f"  {p}", file=sys.stderr)
        return ExitCode.REFUSED
    return ExitCode.OK


def _prebuild_model_library() -> None:
    """Build the compiled model library from the shipped C into the cache now, not on the first use."""
    from . import compiled, functions

    library = functions.load_library()
    if compiled.compilation_enabled() and library["cart_ode"].class_name() == "External":
        print(f"Compiled model library ready in {compiled.cache_folder()} (functions.load uses it)")


def _cmd_demo(args: argparse.Namespace) -> int:
    """The main job: check the derivation, simulate the default launch, optimise it, simulate the optimum."""
    from derivation.command import paper_check

    from .optimal_control import optimize
    from .optimal_control.optimizer import make_solver, make_transcription, shared_optimizer
    from .optimal_control.plots import save_launch_figures
    from .simulate import simulate_launch
    from .simulate.cli import outcome_message

    progress = Progress(enabled=True)
    with run_folder(args.out, "catapult demo") as stage:
        out = Path(args.out)
        checked = paper_check()
        print(f"1. Derivation: {checked.total} discrepancies with the paper as printed, "
              f"{checked.unexplained} unexplained (details: `catapult derive`):")
        for line in checked.lines:
            print(f"   {line}")
        stale = checked.stale
        print("   generated/ is " + ("up to date" if not stale else "STALE: " + "; ".join(stale)))
        print("\n2. Default launch, the paper's constant acceleration (section 8):")
        progress("simulating the default launch")
        launch = simulate_launch()
        written = launch.write(stage / "launch")
        print_summary(launch.summary)
        if launch.exit_code != ExitCode.OK:
            print(f"   {outcome_message(launch)}")
        print(f"   {len(written)} files in {out / 'launch'}")

        target = launch.config.launch.release_speed_mps
        print(f"\n3. Optimal thrust profile for a {format_value('release_speed_mps', target)} release "
              "(minimal peak acceleration, IPOPT):")
        progress("building and solving the optimal control problem")
        best = optimize(target_speed=target)
        print_summary({k: v for k, v in best.summary().items() if not isinstance(v, list | dict)})
        # The same NLP re-solved for a 0.5 m/s faster release, from this solution: what a sweep pays per point.
        optimizer = shared_optimizer(best.problem, make_transcription(None, None), make_solver(None))
        again = optimizer.solve(best.problem.replace(target_speed_mps=target + 0.5), warm_start=best,
                                raise_on_failure=False)
        print(f"   set-up {best.stats.setup_time_s:.3f} s, cold solve {best.stats.solve_time_s:.3f} s "
              f"({best.stats.iterations} iterations); warm re-solve at {target + 0.5:g} m/s "
              f"{again.stats.solve_time_s:.3f} s ({again.stats.iterations} iterations, {again.status}; its solver "
              f"instance built once in {again.stats.setup_time_s:.3f} s)")
        best.save_profile(stage / "optimal" / "profile.json")
        figures = save_launch_figures(best, stage / "optimal")
        print(f"   profile {out / 'optimal' / 'profile.json'} and {len(figures)} figures in {out / 'optimal'}")
        print("\n4. The optimal profile simulated with the variable-step integrator (catapult simulate --profile):")
        progress("simulating the optimal profile")
        check = best.verify()
        verified = check.result
        verified.write(stage / "optimal_launch")
        print_summary({"release_speed_mps": check.release_speed_mps,
                       "release_speed_mismatch_mps": check.release_speed_mismatch_mps,
                       "min_gap_m": check.min_gap_m, "outcome": check.outcome,
                       "peak_accel_g": verified.summary["peak_accel_g"]})
        if verified.exit_code != ExitCode.OK:
            print(f"   {outcome_message(verified)}")
    codes = [launch.exit_code, verified.exit_code]
    return max(codes) if max(codes) != ExitCode.OK or not stale else ExitCode.REFUSED


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``catapult`` command."""
    parser = _Parser(
        prog="catapult",
        description="Model of the levitating cart of a superconducting magnetic UAV catapult (the FP7 GABRIEL "
                    "prototype): derivation, simulation and optimal control of the launch.",
        epilog=EXIT_CODE_HELP,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--no-compile", action="store_true",
                        help="evaluate every CasADi Function on its virtual machine, compile nothing (debugging; "
                             "accepted anywhere on the command line; same as CATAPULT_COMPILE=0)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    d = sub.add_parser("derive", help="derive the equations with SymPy, check them against the paper, export them",
                       description="Derive the equations of motion (paper sections 4-7) with SymPy, compare them "
                                   "with the paper's printed matrices, and export the CasADi functions and the C "
                                   "library.",
                       epilog=EXIT_CODE_HELP, formatter_class=HelpFormatter)
    d.add_argument("--latex", action="store_true", help="print matrices and discrepancies as LaTeX")
    d.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 when the derivation disagrees with the paper beyond the documented "
                        "errata, or when the artifacts are stale")
    d.add_argument("--out", metavar="DIR",
                   help="where to write the artifacts (default: generated/ of the source checkout; an installed "
                        "package needs --out)")
    d.set_defaults(func=_cmd_derive)
    from .simulate.cli import register as register_simulate

    register_simulate(sub)
    from .optimal_control.cli import register as register_optimize

    register_optimize(sub)
    from .studies.cli import register as register_montecarlo

    register_montecarlo(sub)
    demo = sub.add_parser("demo", help="the main job: derivation check, default launch, optimised launch",
                          description="Check the derivation against the paper, simulate the default launch, "
                                      "optimise the thrust profile for its release speed and simulate the optimum.",
                          epilog=EXIT_CODE_HELP, formatter_class=HelpFormatter)
    demo.add_argument("--out", default="out/demo", metavar="DIR",
                      help="where to write figures and CSV (replaced as a whole; default: out/demo)")
    demo.set_defaults(func=_cmd_demo)
    return parser


def _report(command: str, message: str, code: ExitCode, json_reply: bool, details: dict[str, Any] | None = None
            ) -> int:
    print(f"{command}: {message}", file=sys.stderr)
    if json_reply:
        print(json.dumps({"error": message, "exit_code": int(code), **(details or {})}, allow_nan=False))
    return int(code)


def _pipe_closed() -> int:
    """The reader of stdout closed it (``catapult ... | head``): stop without a traceback, and keep Python from
    complaining again when it flushes stdout at exit."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return int(ExitCode.PIPE_CLOSED)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``catapult`` console script; returns the exit code (:class:`~catapult.errors.ExitCode`).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (``sys.argv[1:]`` by default).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--no-compile" in argv:  # a global flag, also after the command
        argv = ["--no-compile", *(a for a in argv if a != "--no-compile")]
    command, json_reply = "catapult", "--json" in argv
    with InterruptWatch() as interrupt:
        try:
            parser = build_parser()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # --help, --version
                return int(exc.code or 0)
            command, json_reply = f"catapult {args.command}", bool(getattr(args, "json", False))
            if args.no_compile:
                os.environ["CATAPULT_COMPILE"] = "0"  # also for the worker processes this command starts
            return int(args.func(args))
        except KeyboardInterrupt:
            return _report(command, "interrupted", ExitCode.INTERRUPTED, json_reply)
        except BrokenPipeError:
            return _pipe_closed()
        except Exception as exc:
            if interrupt.happened:  # Ctrl-C that a solver or integrator turned into its own failure
                return _report(command, "interrupted", ExitCode.INTERRUPTED, json_reply)
            if isinstance(exc, CatapultError):
                return _report(command, str(exc), exc.exit_code, json_reply, exc.details())
            traceback.print_exc()  # a bug: show where
            return _report(command, f"internal error ({type(exc).__name__}: {exc}): this is a bug, please report "
                                    "it with the traceback above", ExitCode.INTERNAL, json_reply)


if __name__ == "__main__":
    raise SystemExit(main())
