"""Helpers shared by the benchmark scripts: plain-text tables and repeated timing."""

from __future__ import annotations

import time
from collections.abc import Callable


def table(rows: list[tuple[str, ...]]) -> str:
    """Plain-text table; the first row is the header, with a rule under it.

    Parameters
    ----------
    rows : list of tuple of str
        Cells, one tuple per row.

    Returns
    -------
    str
        The table, columns padded.
    """
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def best_of(fn: Callable[[], object], repeat: int) -> tuple[list[float], object]:
    """Wall times [s] of ``repeat`` calls of ``fn`` and the last result."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return times, result
