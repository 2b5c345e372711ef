"""What the two-body model costs in a launch and in an optimisation, against the rigid model.

Run from the repository root::

    .venv/bin/python benchmarks/bench_two_body.py [--repeat 10]
    .venv/bin/python benchmarks/bench_two_body.py --optimisation [-N 20] [--vm] [--rk4]

What is timed: the default launch (paper section 8, constant acceleration, release at the end of the powered
section, the cart braking to its stop and the UAV's 2 s of free flight) plus its ``summary``, best and median of
``--repeat`` runs once the segments are compiled and loaded (the first launch of each variant, set-up, is
reported separately). Variants: the rigid model (``cart_ode``, CVODES Adams, the default), the two-body model
(``two_body_ode``: the hook's modes near 50 Hz, 10 % damped) with the default CVODES Adams, with CVODES BDF
(``SimulationOptions(stiff=True)``), and with IDAS. Every figure is also given as a ratio against the rigid
launch of the same run, and the release speeds and the hook's peak force of each variant are printed (the
two-body variants must agree with each other to 1e-6, the peaks, sampled on the 1 ms output grid, to 1e-5).

``--optimisation``: the default problem (minimal peak acceleration, braking included) optimised on either model
(``LaunchProblem(model=...)``) with the same transcription and ``N``: Radau collocation (degree 3) with IPOPT, and
with ``--rk4`` RK4 multiple shooting with the SQP (the two-body model with the steps per interval its hook's
modes need, :func:`catapult.optimal_control.stability.stable_steps`). Reported: the build (``LaunchNLP`` and the
solver, ``setup_time_s``, compilation of the stage functions included unless ``--vm``: CasADi's virtual machine,
``CATAPULT_COMPILE_NLP=0``), the cold solve's time and iterations, the decision variables, and the optimum's
peak acceleration and release time (the two models' agree to about 1e-4 at the default stiffness), each time also
as a ratio against the rigid model's with the same transcription.

A script, not a test: it prints tables and exits 0 (1 when the two-body variants disagree).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _common import best_of, table  # noqa: E402

from catapult.simulate import SimulationOptions, simulate_launch  # noqa: E402

VARIANTS: tuple[tuple[str, str, SimulationOptions], ...] = (
    ("rigid, cvodes (Adams)", "rigid", SimulationOptions()),
    ("two-body, cvodes (Adams)", "two-body", SimulationOptions()),
    ("two-body, cvodes (BDF, stiff=True)", "two-body", SimulationOptions(stiff=True)),
    ("two-body, idas", "two-body", SimulationOptions(integrator="idas")),
)


def optimisation(n: int, rk4: bool) -> int:
    """The optimisation table (``--optimisation``): each model with each transcription at ``N = n``."""
    from catapult.optimal_control import LaunchOptimizer, LaunchProblem, TranscriptionChoice
    from catapult.optimal_control.optimizer import make_transcription

    compiled = os.environ.get("CATAPULT_COMPILE_NLP", "1") != "0"
    print(f"python {platform.python_version()}, {platform.machine()}, N = {n}, stage functions "
          f"{'compiled' if compiled else 'on the virtual machine'}")
    rows = [("model", "transcription", "solver", "variables", "build", "solve", "iterations", "build / rigid",
             "solve / rigid", "peak accel [m/s^2]", "release [s]")]
    kinds = [TranscriptionChoice.RADAU] + ([TranscriptionChoice.MULTIPLE_SHOOTING] if rk4 else [])
    code = 0
    for kind in kinds:
        rigid = None
        for model in ("rigid", "two-body"):
            problem = LaunchProblem(model=model)
            transcription = (make_transcription(kind, n, problem) if kind is TranscriptionChoice.MULTIPLE_SHOOTING
                             else kind.make(n))
            optimizer = LaunchOptimizer(problem, transcription)
            result = optimizer.solve()
            code |= 0 if result.success else 1
            stats = result.stats
            rigid = (optimizer.setup_time_s, stats.solve_time_s) if rigid is None else rigid
            rows.append((model, transcription.describe(), optimizer.solver.describe(), str(optimizer.nlp.n_w),
                         f"{optimizer.setup_time_s:.1f} s", f"{stats.solve_time_s:.1f} s", str(stats.iterations),
                         f"{optimizer.setup_time_s / rigid[0]:.1f}x", f"{stats.solve_time_s / rigid[1]:.1f}x",
                         f"{result.peak_accel_mps2:.6f}", f"{result.release_time_s:.6f}"))
    print(table(rows))
    return code


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10, help="timed launches per variant (default: %(default)s)")
    parser.add_argument("--optimisation", action="store_true", help="time optimisations instead of launches")
    parser.add_argument("-N", type=int, default=20, help="powered intervals of --optimisation (default: %(default)s)")
    parser.add_argument("--vm", action="store_true", help="--optimisation's stage functions on CasADi's virtual "
                                                          "machine (CATAPULT_COMPILE_NLP=0)")
    parser.add_argument("--rk4", action="store_true", help="--optimisation with RK4 multiple shooting too")
    args = parser.parse_args(argv)
    if args.optimisation:
        if args.vm:
            os.environ["CATAPULT_COMPILE_NLP"] = "0"
        return optimisation(args.N, args.rk4)
    print(f"python {platform.python_version()}, {platform.machine()}, {args.repeat} launches per variant")
    rows = [("variant", "set-up (first launch)", "best", "median", "best / rigid", "release speed [m/s]",
             "hook peak [N]")]
    rigid_best, speeds, peaks = None, {}, {}
    for label, model, options in VARIANTS:
        start = time.perf_counter()
        simulate_launch(model=model, options=options).summary  # noqa: B018 (compiles and loads)
        setup = time.perf_counter() - start
        times, result = best_of(lambda m=model, o=options: simulate_launch(model=m, options=o).summary,
                                args.repeat)
        summary = result
        best = min(times)
        rigid_best = best if rigid_best is None else rigid_best
        speeds[label], peaks[label] = summary["release_speed_mps"], summary["hook_peak_force_N"]
        rows.append((label, f"{setup:.2f} s", f"{1e3 * best:.1f} ms", f"{1e3 * statistics.median(times):.1f} ms",
                     f"{best / rigid_best:.1f}x", f"{summary['release_speed_mps']:.9f}",
                     f"{summary['hook_peak_force_N']:.4f}"))
    print(table(rows))
    two = [k for k in speeds if k.startswith("two-body")]
    spread = max(abs(speeds[k] / speeds[two[0]] - 1) for k in two)
    peak_spread = max(abs(peaks[k] / peaks[two[0]] - 1) for k in two)
    print(f"two-body variants: release speeds agree to {spread:.1e}, hook peaks to {peak_spread:.1e} (relative)")
    return 0 if spread <= 1e-6 and peak_spread <= 1e-5 else 1


if __name__ == "__main__":
    sys.exit(main())
