"""Command line: ``catapult derive | simulate | optimize | demo``.

Exit codes (DESIGN.md): 0 success; 1 the physics or the solver says no; 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

__all__ = ["main"]

EXIT_OK, EXIT_PHYSICS, EXIT_INPUT = 0, 1, 2


def _cmd_derive(args: argparse.Namespace) -> int:
    # SymPy is imported only here: the rest of the CLI runs without it.
    from derivation import paper
    from derivation.report import derivation_report

    print(derivation_report(latex=args.latex), end="")
    problems = paper.unexplained()
    if args.check and problems:
        print("derive --check FAILED:", file=sys.stderr)
        for p in problems:
            print(f"  {p}", file=sys.stderr)
        return EXIT_PHYSICS
    if args.check:
        print("derive --check: every discrepancy with the paper is a documented erratum.")
    return EXIT_OK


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
                   help="exit 1 when the derivation disagrees with the paper beyond the documented errata")
    d.set_defaults(func=_cmd_derive)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``catapult`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad options, 0 on --help
        return int(exc.code or 0)
    return int(args.func(args))


if __name__ == "__main__":
    raise SystemExit(main())
