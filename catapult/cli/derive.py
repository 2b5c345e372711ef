"""``catapult derive``: derive the equations with SymPy, check them against the paper, export the artifacts.

::

    catapult derive [--latex] [--check] [--out DIR]

SymPy is imported only here, through the derivation's one entry point (:mod:`derivation.command`): the rest of
the command line runs without it. Without ``--out`` the artifacts go to ``generated/`` of the source checkout
(an installed package needs ``--out``); ``--check`` writes nothing and exits 1 when the derivation disagrees
with the paper beyond the documented errata or the artifacts are stale.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from catapult.cli.arguments import add_command
from catapult.cli.outputs import check_writable_folder
from catapult.cli.terminal import Progress
from catapult.contract.atomic import stale_temporaries
from catapult.errors import ExitCode, UsageError

__all__ = ["prebuild_model_library", "register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``catapult derive`` to ``subparsers``; returns its parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-commands of ``catapult`` (:func:`catapult.cli.main.build_parser`).
    """
    d = add_command(subparsers, "derive", "derive the equations with SymPy, check them against the paper, export them",
                    "Derive the equations of motion (paper sections 4-7) with SymPy, compare them with the paper's "
                    "printed matrices, and export the CasADi functions and the C library.", run)
    d.add_argument("--latex", action="store_true", help="print matrices and discrepancies as LaTeX")
    d.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 when the derivation disagrees with the paper beyond the documented "
                        "errata, or when the artifacts are stale")
    d.add_argument("--out", metavar="DIR",
                   help="where to write the artifacts (default: generated/ of the source checkout; an installed "
                        "package needs --out)")
    return d


def run(args: argparse.Namespace) -> int:
    """Run ``catapult derive`` with parsed ``args``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`register`'s parser.
    """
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
        from catapult.runtime.functions import generated_dir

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
        prebuild_model_library()
    if outcome.problems:
        print("Unexplained discrepancies with the paper:", file=sys.stderr)
        for p in outcome.problems:
            print(f"  {p}", file=sys.stderr)
        return ExitCode.REFUSED
    return ExitCode.OK


def prebuild_model_library() -> None:
    """Build the compiled model library from the shipped C into the cache now, not on the first use."""
    from catapult.runtime import compiled, functions

    library = functions.load_library()
    if compiled.compilation_enabled() and library["cart_ode"].class_name() == "External":
        print(f"Compiled model library ready in {compiled.cache_folder()} (functions.load uses it)")
