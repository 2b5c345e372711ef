"""The one entry point of the command line into the derivation: ``catapult derive`` and step 1 of ``demo``.

``catapult.cli`` imports this module only (and only inside those two commands), so the numeric layer never
imports SymPy at start-up and the import graph stays ``contract <- derivation -> generated -> catapult``
with the derivation reached through :func:`derive` and :func:`paper_check`. Both return plain records; the
command line decides what they mean as exit codes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from derivation import export, paper
from derivation.report import derivation_report

__all__ = ["DeriveOutcome", "PaperCheck", "checkout_generated_dir", "derive", "paper_check"]


@dataclass(frozen=True)
class DeriveOutcome:
    """What :func:`derive` did.

    Attributes
    ----------
    report : str
        The derivation report (matrices, discrepancies with the paper, notation remarks).
    problems : list of str
        Unexplained discrepancies with the paper and, with ``check``, why ``generated/`` is stale; empty
        when all is well.
    summary : str
        One line: what was exported, or that the check passed.
    """

    report: str
    problems: list[str]
    summary: str


@dataclass(frozen=True)
class PaperCheck:
    """The derivation against the paper as printed, and the state of ``generated/`` (``demo``, step 1).

    Attributes
    ----------
    lines : list of str
        One line per discrepancy (``total`` lines): a matrix entry, ``"(6.4) M[2,6]: printed S_z, derived S_x"``,
        or a whole row that inherits a misprint, with its note.
    total, unexplained : int
        Number of discrepancies, and of those no documented erratum explains.
    stale : list of str
        Why ``generated/`` is stale (empty when up to date).
    """

    lines: list[str]
    total: int
    unexplained: int
    stale: list[str]


def checkout_generated_dir() -> Path | None:
    """The repository's ``generated/`` in a source checkout (where ``derive`` writes by default), else None.

    An installed package is not a checkout: ``catapult derive`` never writes into it.
    """
    return export.GENERATED_DIR if (export.ROOT / "pyproject.toml").is_file() else None


def derive(*, latex: bool = False, check: bool = False, out: Path | None = None,
           progress: Callable[[str], None] | None = None) -> DeriveOutcome:
    """Derive and compare with the paper; then export to ``out`` or, with ``check``, only check it.

    Parameters
    ----------
    latex : bool
        Matrices and discrepancies as LaTeX in the report.
    check : bool
        Write nothing; report ``out`` as a problem when it is stale.
    out : pathlib.Path, optional
        The artifacts' folder (the repository's ``generated/`` by default).
    progress : callable, optional
        Called with one line before each long step (the derivation, the export).
    """
    say = progress if progress is not None else (lambda message: None)
    say("deriving the equations with SymPy and comparing them with the paper")
    report = derivation_report(latex=latex)
    problems = list(paper.unexplained())
    out_dir = Path(out) if out is not None else export.GENERATED_DIR
    if check:
        problems += export.check_generated(out_dir)
        return DeriveOutcome(report, problems, "derive --check: every discrepancy with the paper is a documented "
                                               f"erratum, and {out_dir} is up to date.")
    say(f"exporting the CasADi functions and the C library to {out_dir}")
    result = export.export(out_dir)
    changed = ", ".join(result.changed) if result.changed else "nothing (already up to date)"
    return DeriveOutcome(report, problems, f"Exported {len(result.files) + 1} files to {out_dir.resolve()} "
                                           f"(stamp {result.stamp[:12]}); changed: {changed}")


def paper_check() -> PaperCheck:
    """The discrepancies with the paper as printed and the staleness of ``generated/`` (no files written)."""
    found = paper.discrepancies()
    lines = [f"({d.equation}) {d.quantity}[{d.row},{d.col}]: printed {d.printed}, derived {d.derived}"
             if d.col is not None else f"({d.equation}) {d.quantity}, row {d.row}: {d.note}" for d in found]
    return PaperCheck(lines, len(found), sum(not d.explained for d in found), export.check_generated())
