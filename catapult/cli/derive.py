"""``catapult derive``: derive the equations with SymPy, check them against the paper, export the artifacts.

::

    catapult derive [--latex] [--check] [--out DIR]

SymPy is imported only here, through the derivation's one entry point (:mod:`derivation.command`): the rest of
the command line runs without it. Without ``--out`` the artifacts go to ``generated/`` of the source checkout
(an installed package needs ``--out``); any other ``--out`` is a run folder, guarded and replaced as a whole
like those of the other commands (:mod:`catapult.cli.outputs`). ``--check`` writes nothing and exits 1 when
the derivation disagrees with the paper beyond the documented errata or the artifacts are stale.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path
from typing import Any

from catapult.cli.arguments import add_command
from catapult.cli.outputs import read_marker, run_folder
from catapult.cli.terminal import Progress
from catapult.contract.atomic import stale_temporaries
from catapult.errors import ExitCode, UsageError

__all__ = ["prebuild_model_library", "register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``catapult derive`` to ``subparsers``; returns its parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-commands of ``catapult`` (:func:`catapult.cli.app.build_parser`).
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

    The checkout's ``generated/`` (the default) is the project's own artifact folder: its files are replaced
    one by one, atomically, and only when they change. Any other ``--out`` is a run folder
    (:mod:`catapult.cli.outputs`): refused before deriving when it holds files no ``catapult derive`` run
    wrote, and replaced as a whole by the new artifacts and their run marker.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`register`'s parser.
    """
    from derivation.command import checkout_generated_dir, derive

    checkout = checkout_generated_dir()
    in_checkout = checkout is not None and (args.out is None or Path(args.out).resolve() == checkout.resolve())
    if args.check:  # only reads: a read-only folder is fine
        if args.out is not None:
            out_dir = Path(args.out)
            if out_dir.exists() and not out_dir.is_dir():
                raise UsageError(f"--out {out_dir} is a file: expected a folder", field="--out")
        elif checkout is not None:
            out_dir = checkout
        else:
            from catapult.runtime.functions import generated_dir

            out_dir = generated_dir()
        return _check(derive(latex=args.latex, check=True, out=out_dir, progress=Progress(enabled=True)),
                      stale_temporaries(out_dir))
    if in_checkout:
        leftovers = stale_temporaries(checkout)
        for path in leftovers:  # left by an interrupted derive: the files they were to replace are intact
            path.unlink(missing_ok=True)
        outcome = derive(latex=args.latex, out=checkout, progress=Progress(enabled=True))
        print(outcome.report, end="")
        print(outcome.summary)
        if leftovers:
            print(f"Removed {len(leftovers)} temporary file(s) left by an interrupted derive.")
        prebuild_model_library()
        return _problems(outcome.problems)
    if args.out is None:
        raise UsageError("this is an installed package, not a source checkout: derive never writes into the "
                         "installed package; pass --out DIR to write the artifacts into DIR", field="--out")
    with run_folder(args.out, "catapult derive") as stage:
        _seed(Path(args.out), stage)
        outcome = derive(latex=args.latex, out=stage, progress=Progress(enabled=True))
        _drop_unlisted(stage)
        summary = outcome.summary.replace(str(stage.resolve()), str(Path(args.out).resolve()))
    print(outcome.report, end="")
    print(summary)
    return _problems(outcome.problems)


def _check(outcome: Any, leftovers: list[Path]) -> int:
    """Report ``derive --check``: exit 1 with the problems (and an interrupted derive's leftovers), else 0."""
    print(outcome.report, end="")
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


def _problems(problems: list[str]) -> int:
    if problems:
        print("Unexplained discrepancies with the paper:", file=sys.stderr)
        for p in problems:
            print(f"  {p}", file=sys.stderr)
        return ExitCode.REFUSED
    return ExitCode.OK


def _seed(target: Path, stage: Path) -> None:
    """Copy the earlier run's artifacts into ``stage``, so that the export rewrites (and reports) only what changed."""
    marker = read_marker(target) if target.is_dir() else None
    for rel in marker["files"] if marker is not None else []:
        if not (target / rel).is_file():  # removed by hand since: the export writes it again
            continue
        (stage / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(target / rel, stage / rel)


def _drop_unlisted(stage: Path) -> None:
    """Remove the seeded artifacts that the new ``MANIFEST.json`` no longer lists (a function renamed away)."""
    manifest = stage / "MANIFEST.json"
    listed = set(json.loads(manifest.read_text())["files"]) | {"MANIFEST.json"} if manifest.is_file() else set()
    for path in sorted(stage.rglob("*"), reverse=True):  # a folder after its content
        if path.is_file() and path.relative_to(stage).as_posix() not in listed:
            path.unlink()
        elif path.is_dir() and not any(path.iterdir()):
            path.rmdir()


def prebuild_model_library() -> None:
    """Build the compiled model library from the shipped C into the cache now, not on the first use."""
    from catapult.runtime import compiled, functions

    library = functions.load_library()
    if compiled.compilation_enabled() and library["cart_ode"].class_name() == "External":
        print(f"Compiled model library ready in {compiled.cache_folder()} (functions.load uses it)")
