"""Run every ``benchmarks/bench_*.py``, each in its own interpreter, and print their output (``make bench``).

Usage, from the repository root::

    .venv/bin/python benchmarks/run_all.py [NAME_SUBSTRING ...]

With arguments, only the benchmarks whose file name contains one of them run. The benchmarks run one after
the other (they time themselves; running them side by side would distort the figures). The exit code is 0
when every benchmark exited with 0, else 1; a summary table lists each one's exit code and wall time.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def discover(filters: list[str]) -> list[Path]:
    """The benchmark scripts, sorted by name, restricted to names containing one of ``filters`` if any."""
    scripts = sorted(HERE.glob("bench_*.py"))
    if filters:
        scripts = [s for s in scripts if any(f in s.name for f in filters)]
    return scripts


def main(argv: list[str] | None = None) -> int:
    filters = list(sys.argv[1:] if argv is None else argv)
    scripts = discover(filters)
    if not scripts:
        print(f"no benchmarks/bench_*.py matches {filters}", file=sys.stderr)
        return 1
    summary = []
    for script in scripts:
        print(f"==== {script.relative_to(ROOT)} ====", flush=True)
        t0 = time.perf_counter()
        # Output is passed straight through, so long benchmarks show progress as they go.
        code = subprocess.run([sys.executable, str(script)], cwd=ROOT, check=False).returncode
        summary.append((script.name, code, time.perf_counter() - t0))
        print(flush=True)
    width = max(len(name) for name, _, _ in summary)
    print(f"{'benchmark':<{width}}  exit  wall time [s]")
    print(f"{'-' * width}  ----  -------------")
    for name, code, seconds in summary:
        print(f"{name:<{width}}  {code:>4}  {seconds:13.1f}")
    return 0 if all(code == 0 for _, code, _ in summary) else 1


if __name__ == "__main__":
    raise SystemExit(main())
