"""Time the whole ``catapult derive`` run from a fresh process.

Usage::

    .venv/bin/python benchmarks/bench_derive.py [--repeat 5] [--check]

Each repetition starts a new interpreter (``.venv/bin/catapult derive``, or ``python -m catapult.cli derive``
when the console script is not installed), so imports, the SymPy derivation and whatever ``derive`` writes are
all in the figure. Prints the machine and its load, min and median wall time [s], the median CPU time and
the target; exits 0 when every run succeeded (whether or not the target is met), 1 when ``catapult derive``
failed.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

TARGET_S = 20.0
TARGET = f"< {TARGET_S:g} s on this 2-core machine"


def derive_command(check: bool) -> list[str]:
    """The command line of ``catapult derive`` for the running interpreter's environment.

    Parameters
    ----------
    check : bool
        Append ``--check`` (compare with the paper and ``generated/`` without writing anything).

    Returns
    -------
    list of str
        The argv to run.
    """
    script = Path(sys.executable).with_name("catapult")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "catapult.cli"]
    return [*cmd, "derive", *(["--check"] if check else [])]


def time_once(cmd: Sequence[str], cwd: Path) -> tuple[float, float]:
    """Run ``cmd`` once in a fresh process and return its wall time and CPU time [s].

    Parameters
    ----------
    cmd : sequence of str
        The command.
    cwd : pathlib.Path
        Working directory (the repository root).

    Returns
    -------
    tuple of float
        Elapsed wall-clock time [s] and the child's user + system CPU time [s] (less sensitive to other load).

    Raises
    ------
    RuntimeError
        When the command exits non-zero; the message carries the end of its stderr.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True, check=False,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr[-2000:]}")
    return elapsed, cpu


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print the table; return the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="number of fresh-process runs (default 5)")
    parser.add_argument("--check", action="store_true", help="time `catapult derive --check` instead")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat = {args.repeat}: expected at least 1")

    root = Path(__file__).resolve().parents[1]
    cmd = derive_command(args.check)
    load = os.getloadavg()[0]  # other work on the machine inflates wall times: reported with them
    try:
        runs = [time_once(cmd, root) for _ in range(args.repeat)]
    except RuntimeError as exc:
        print(f"bench_derive: {exc}", file=sys.stderr)
        return 1

    times, cpus = [w for w, _ in runs], [c for _, c in runs]
    best, median = min(times), statistics.median(times)
    rows = [
        ("benchmark", "catapult " + " ".join(cmd[cmd.index("derive"):])),
        ("machine", f"{platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}"),
        ("load average", f"{load:.2f} (1 min, before the runs)"),
        ("repetitions", f"{len(times)} (fresh process each)"),
        ("min [s]", f"{best:.2f}"),
        ("median [s]", f"{median:.2f}"),
        ("all [s]", ", ".join(f"{t:.2f}" for t in times)),
        ("cpu median [s]", f"{statistics.median(cpus):.2f} (user + sys of the child)"),
        ("target", TARGET),
        ("met", "yes" if median < TARGET_S else "NO"),
    ]
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
