"""Command line: ``catapult derive | simulate | optimize | demo`` (``catapult COMMAND --help``).

Exit codes (DESIGN.md): 0 success; 1 the physics or the solver says no; 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["main"]

EXIT_OK, EXIT_PHYSICS, EXIT_INPUT = 0, 1, 2


def _cmd_derive(args: argparse.Namespace) -> int:
    # SymPy is imported only here, through the derivation's one entry point: the rest of the CLI runs without it.
    from derivation.command import checkout_generated_dir, derive

    checkout = checkout_generated_dir()
    if args.out:
        out_dir = Path(args.out)
    elif checkout is not None:
        out_dir = checkout
    elif args.check:
        from .functions import generated_dir

        out_dir = generated_dir()
    else:
        print("catapult derive: this is an installed package, not a source checkout: it never writes into "
              "the installed package; pass --out DIR to write the artifacts into DIR", file=sys.stderr)
        return EXIT_INPUT
    outcome = derive(latex=args.latex, check=args.check, out=out_dir)
    print(outcome.report, end="")
    if args.check:
        if outcome.problems:
            print("derive --check FAILED:", file=sys.stderr)
            for p in outcome.problems:
                print(f"  {p}", file=sys.stderr)
            return EXIT_PHYSICS
        print(outcome.summary)
        return EXIT_OK
    print(outcome.summary)
    if outcome.problems:
        print("Unexplained discrepancies with the paper:", file=sys.stderr)
        for p in outcome.problems:
            print(f"  {p}", file=sys.stderr)
        return EXIT_PHYSICS
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    """The main job: check the derivation, simulate the default launch, optimise it, simulate the optimum."""
    from derivation.command import paper_check

    from .simulate import simulate_launch

    out = Path(args.out)
    checked = paper_check()
    print(f"1. Derivation: {checked.total} discrepancies with the paper as printed, "
          f"{checked.unexplained} unexplained (details: `catapult derive`):")
    for line in checked.lines:
        print(f"   {line}")
    stale = checked.stale
    print("   generated/ is " + ("up to date" if not stale else "STALE: " + "; ".join(stale)))
    print("\n2. Default launch, the paper's constant acceleration (section 8):")
    launch = simulate_launch()
    written = launch.write(out / "launch")
    _print_summary(launch.summary)
    print(f"   {len(written)} files in {out / 'launch'}")

    from .optimal_control import optimize
    from .optimal_control.plots import save_launch_figures

    target = launch.config.launch.release_speed_mps
    print(f"\n3. Optimal thrust profile for a {target:g} m/s release (minimal peak acceleration, IPOPT):")
    best = optimize(target_speed=target)
    _print_summary({k: v for k, v in best.summary().items() if not isinstance(v, list | dict)})
    profile = best.save_profile(out / "optimal" / "profile.json")
    figures = save_launch_figures(best, out / "optimal")
    print(f"   profile {profile} and {len(figures)} figures in {out / 'optimal'}")
    print("\n4. The optimal profile simulated with the variable-step integrator (catapult simulate --profile):")
    check = best.verify()
    verified = check.result
    verified.write(out / "optimal_launch")
    _print_summary({"release_speed_mps": check.release_speed_mps,
                    "release_speed_mismatch_mps": check.release_speed_mismatch_mps,
                    "min_gap_m": check.min_gap_m, "outcome": check.outcome,
                    "peak_accel_g": verified.summary["peak_accel_g"]})
    codes = [launch.exit_code, verified.exit_code]
    return max(codes) if max(codes) != EXIT_OK or not stale else EXIT_PHYSICS


def _print_summary(summary: dict) -> None:
    for key, value in summary.items():
        shown = f"{value:.6g}" if isinstance(value, float) else value
        print(f"   {key:28s} {shown}")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``catapult`` command."""
    parser = argparse.ArgumentParser(
        prog="catapult",
        description="Model of the levitating cart of a superconducting magnetic UAV catapult.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    d = sub.add_parser("derive", help="derive the equations with SymPy, check them against the paper")
    d.add_argument("--latex", action="store_true", help="print matrices and discrepancies as LaTeX")
    d.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 when the derivation disagrees with the paper beyond the documented "
                        "errata, or when generated/ is stale")
    d.add_argument("--out", metavar="DIR", help="where to write the artifacts (default: the repository's generated/)")
    d.set_defaults(func=_cmd_derive)
    from .simulate.cli import register as register_simulate

    register_simulate(sub)
    from .optimal_control.cli import register as register_optimize

    register_optimize(sub)
    demo = sub.add_parser("demo", help="the main job: derivation check, default launch, optimised launch")
    demo.add_argument("--out", default="out/demo", metavar="DIR", help="where to write figures and CSV")
    demo.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``catapult`` console script; returns the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after ``catapult`` (``sys.argv[1:]`` by default).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad options, 0 on --help
        return int(exc.code or 0)
    return int(args.func(args))


if __name__ == "__main__":
    raise SystemExit(main())
