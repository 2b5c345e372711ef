"""Wall time of the whole ``catapult derive`` (report, paper check, export, C generation) from a fresh process.

Run from the repository root::

    .venv/bin/python benchmarks/bench_derive_export.py [--repeat 3]

Each repetition starts a new interpreter (``python -m catapult.cli derive --out DIR``) writing into a fresh
temporary folder, so nothing is cached between runs and the repository's ``generated/`` is not touched.
Reported: every run's time and exit code, min and median. Target: under 30 s.

A script, not a test: it prints a table and exits 0 (1 when a run fails).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import table

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 30.0



def run_derive(out_dir: Path) -> tuple[float, int, str]:
    """Time one ``catapult derive --out out_dir`` in a new interpreter.

    Returns
    -------
    seconds, exit_code, last_line
        Wall time [s], the exit code and the last line it printed (the export summary).
    """
    command = [sys.executable, "-m", "catapult.cli", "derive", "--out", str(out_dir)]
    t0 = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - t0
    lines = (done.stdout + done.stderr).strip().splitlines()
    return elapsed, done.returncode, lines[-1] if lines else ""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="number of runs (default 3)")
    args = parser.parse_args(argv)
    load1, load5, _ = os.getloadavg()
    print(f"catapult derive from a fresh process, {args.repeat} runs, {os.cpu_count()} cores, "
          f"load average {load1:.1f} (1 min) {load5:.1f} (5 min) at the start")
    rows = [("run", "wall time [s]", "exit code", "files written")]
    times, failed = [], False
    with tempfile.TemporaryDirectory(prefix="bench-derive-") as tmp:
        for k in range(args.repeat):
            out_dir = Path(tmp) / f"run{k}"
            seconds, code, last = run_derive(out_dir)
            n_files = sum(1 for p in out_dir.rglob("*") if p.is_file()) if out_dir.is_dir() else 0
            rows.append((str(k + 1), f"{seconds:.1f}", str(code), str(n_files)))
            times.append(seconds)
            if code != 0:
                failed = True
                print(f"run {k + 1} exited with {code}: {last}")
    print(table(rows))
    print(table([("derive", "min [s]", "median [s]", "target [s]"),
                 ("report + check + export + C", f"{min(times):.1f}", f"{statistics.median(times):.1f}",
                  f"< {TARGET_S:.0f}")]))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
