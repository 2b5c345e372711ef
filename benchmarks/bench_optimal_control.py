"""Speed of ``catapult.optimal_control`` on the full 6-DOF model: set-up, solve, warm re-solve, sweep, solvers.

Run from the repository root::

    .venv/bin/python benchmarks/bench_optimal_control.py [-N 100] [--transcription radau] [--degree 3]
                                                         [--no-fatrop] [--no-sweep]

On the default catapult and the default problem (minimal peak acceleration with a small jerk weight, thrust
from zero within its slew rate, gaps in [2, 30] mm, braking phase included), ``N`` powered intervals:

1. set-up: building the NLP (:class:`~catapult.optimal_control.nlp.LaunchNLP`) and the solver (CasADi's
   derivative functions, sparsity patterns) -- target 0.5 s;
2. the cold solve from the constant-acceleration guess -- target 0.3 s (IPOPT);
3. a warm-started re-solve of the same NLP for a new target speed (+1 m/s; the previous solution, time-scaled,
   with IPOPT's warm-start options) -- target 0.1 s; building the warm-start solver instance is reported apart;
4. the 13-point sweep ``target_speed = 12:24:13`` over the default powered length, each point warm-started
   from the previous one -- target 3 s (solver time; the wall time with set-up is reported too);
5. steps 1-3 again with fatrop;
6. steps 1-3 with IPOPT on the compiled stage functions (``Solver(compiled=True)``: the stage functions and
   their first and second derivatives built once into the compiled-function cache; set-up is then loading
   them; the first build is printed on stderr with its time).

Cold and warm solves are repeated ``--repeat`` times (default 5): min and median.

It prints the machine, the 1-minute load average before the runs, and a table (measured, iterations,
target, met). A script, not a test: exit 0 when every step ran, 1 when one failed.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _common import table  # noqa: E402

from catapult.optimal_control import (  # noqa: E402
    DirectCollocation,
    LaunchOptimizer,
    LaunchProblem,
    MultipleShooting,
    Solver,
    SolverChoice,
    SolverFailed,
    TranscriptionChoice,
    sweep,
)

Transcription = DirectCollocation | MultipleShooting
TARGETS_S = {"setup": 0.5, "solve": 0.3, "warm": 0.1, "sweep": 3.0}



def _row(step: str, solver: str, seconds: float, iterations: str, target: float | None) -> tuple[str, ...]:
    met = "" if target is None else ("yes" if seconds <= target else "NO")
    return (step, solver, f"{seconds:.3f}", iterations, "" if target is None else f"{target:g}", met)


def bench_solver(choice: SolverChoice, transcription: Transcription, *, compiled: bool = False,
                 repeat: int = 1) -> list[tuple[str, ...]]:
    """Set-up, cold solve and warm re-solve with one solver (cold and warm ``repeat`` times: min, median)."""
    problem = LaunchProblem()
    label = choice.value + (", compiled" if compiled else "")
    start = time.perf_counter()
    optimizer = LaunchOptimizer(problem, transcription, Solver(choice=choice, compiled=compiled))
    setup = time.perf_counter() - start
    colds = [optimizer.solve() for _ in range(repeat)]
    cold = colds[-1]
    new = problem.replace(target_speed_mps=problem.target + 1.0)
    warms = [optimizer.solve(new, warm_start=cold) for _ in range(repeat)]
    warm = warms[-1]
    print(f"  {label}: peak {cold.peak_accel_mps2:.6f} m/s^2 ({cold.status}); re-solve at {new.target:g} m/s: "
          f"peak {warm.peak_accel_mps2:.6f} m/s^2 ({warm.status})", flush=True)

    def spread(results: list) -> tuple[float, str]:
        times = [r.stats.solve_time_s for r in results]
        note = f" (median {statistics.median(times):.3f})" if len(times) > 1 else ""
        return min(times), note

    cold_s, cold_note = spread(colds)
    warm_s, warm_note = spread(warms)
    rows = [
        _row("set-up (NLP + solver)" + (" incl. loading the compiled stages" if compiled else ""), label, setup, "",
             TARGETS_S["setup"]),
        _row(f"cold solve, min of {repeat}{cold_note}", label, cold_s, str(cold.stats.iterations), TARGETS_S["solve"]),
        _row(f"warm re-solve, target +1 m/s, min of {repeat}{warm_note}", label, warm_s, str(warm.stats.iterations),
             TARGETS_S["warm"]),
    ]
    if warms[0].stats.setup_time_s > 0:
        rows.append(_row("  building the warm-start instance", label, warms[0].stats.setup_time_s, "", None))
    return rows


def bench_sweep(transcription: Transcription) -> list[tuple[str, ...]]:
    """The 13-point target-speed sweep over the default powered length."""
    problem = LaunchProblem()
    result = sweep(problem.config, target_speeds=np.linspace(12.0, 24.0, 13),
                   powered_lengths=[problem.config.track.powered_length_m], transcription=transcription)
    print(result.table(), flush=True)
    solved = sum(p.success for p in result.points)
    iterations = sum(p.iterations for p in result.points)
    failed = [f"{p.target_speed_mps:g} m/s: {p.status}" for p in result.points if not p.success]
    if failed:
        print("  not solved: " + "; ".join(failed), flush=True)
    return [
        _row(f"sweep 12:24:13 ({solved}/13 solved), solver time", "ipopt", result.solve_time_s, str(iterations),
             TARGETS_S["sweep"]),
        _row("sweep, wall time with set-up", "ipopt", result.wall_time_s, "", None),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-N", type=int, default=100, help="powered intervals (default 100)")
    parser.add_argument("--transcription", choices=[t.value for t in TranscriptionChoice],
                        default=TranscriptionChoice.RADAU.value)
    parser.add_argument("--degree", type=int, default=3, help="collocation degree (default 3)")
    parser.add_argument("--no-fatrop", action="store_true", help="skip fatrop")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sweep")
    parser.add_argument("--no-compiled", action="store_true", help="skip IPOPT on compiled stage functions")
    parser.add_argument("--repeat", type=int, default=5, help="cold and warm solves per solver (min, median)")
    args = parser.parse_args(argv)
    transcription = TranscriptionChoice(args.transcription).make(args.N, degree=args.degree)
    print(f"machine: {platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}; "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"default catapult and problem, {transcription.describe()}", flush=True)
    rows = [("step", "solver", "measured [s]", "iterations", "target [s]", "met")]
    code = 0
    steps = [lambda: bench_solver(SolverChoice.IPOPT, transcription, repeat=args.repeat)]
    if not args.no_compiled:
        steps.append(lambda: bench_solver(SolverChoice.IPOPT, transcription, compiled=True, repeat=args.repeat))
    if not args.no_sweep:
        steps.append(lambda: bench_sweep(transcription))
    if not args.no_fatrop:
        steps.append(lambda: bench_solver(SolverChoice.FATROP, transcription))
    for step in steps:
        try:
            rows += step()
        except SolverFailed as exc:
            print(f"  failed: {exc}", flush=True)
            code = 1
    print(table(rows))
    return code


if __name__ == "__main__":
    raise SystemExit(main())
