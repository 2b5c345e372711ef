"""The robust (multi-scenario) launch profile: its solve time for K = 1, 3, 5, and the stacked alternative's C.

Run from the repository root::

    .venv/bin/python benchmarks/bench_robust.py [-N 100] [--scenarios 1 3 5] [--repeat 2] [--stacked 1 2 3 5]
                                                [--compile-max 2]

1. **Solve time.** The study ``catapult/data/closed_loop_study.toml``, the scenarios of
   :func:`catapult.studies.robust.draw_scenarios` (seed 0), RK4 multiple shooting at ``-N``, powered phase:
   :func:`catapult.optimal_control.robust.solve_robust` (IPOPT on the K copies, block-diagonal derivatives from
   the compiled stages, the coupling rows) for each K, best of ``--repeat``, against the peers in the same run:
   the nominal problem alone by the default SQP and by IPOPT on the same single-scenario NLP (the ratio is
   against IPOPT's). Printed: iterations, the solve time, the time per iteration, the build of the NLP, and the
   price of robustness (the nominal peak of the robust command against the nominal-only optimum's).
2. **The stacked alternative** (K scenario states in one stage state, so that the SQP's stage structure stays):
   the powered interval's stage function of the NLP (:class:`catapult.optimal_control.derivatives.StageFamily`)
   built for K copies sharing the control, its derivatives generated as the SQP needs them (Jacobian, gradient,
   Hessian of the Lagrangian), its C written by CasADi and compiled as the optimiser compiles its stages
   (``gcc -O1``): the lines of C for each K of ``--stacked``, the compile time up to ``--compile-max``. A script,
   not a test: exit 0.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import best_of, table  # noqa: E402

from catapult.optimal_control import LaunchOptimizer, LaunchProblem, MultipleShooting, Solver  # noqa: E402
from catapult.optimal_control.derivatives import StageFamily  # noqa: E402
from catapult.optimal_control.layouts import PROBLEM_VECTOR  # noqa: E402
from catapult.optimal_control.nlp import LaunchNLP  # noqa: E402
from catapult.optimal_control.robust import solve_robust  # noqa: E402
from catapult.optimal_control.stages import interval_stage  # noqa: E402
from catapult.studies import load_study  # noqa: E402
from catapult.studies.robust import draw_scenarios  # noqa: E402

STUDY = ROOT / "catapult" / "data" / "closed_loop_study.toml"


def _solves(n: int, scenarios: list[int], repeat: int) -> None:
    study = load_study(STUDY)
    problem = LaunchProblem(study.config, braking=False)
    transcription = MultipleShooting(n)
    rows = [("solve", "K", "iterations", "best [s]", "per iteration [ms]", "build [s]", "x IPOPT nominal",
             "nominal peak [m/s^2]", "nominal-only peak [m/s^2]")]
    sqp = LaunchOptimizer(problem, transcription)
    ipopt = LaunchOptimizer(problem, transcription, Solver("ipopt"))
    sqp.solve()
    ipopt.solve()  # the first solves build the solver Functions: not timed
    t_sqp, r_sqp = best_of(lambda: sqp.solve(), repeat)
    t_ip, r_ip = best_of(lambda: ipopt.solve(), repeat)
    for name, times, result in (("nominal, SQP", t_sqp, r_sqp), ("nominal, IPOPT", t_ip, r_ip)):
        it = result.stats.iterations
        rows.append((name, "1", str(it), f"{min(times):.3f}", f"{1e3 * min(times) / max(it, 1):.1f}", "-",
                     f"{min(times) / min(t_ip):.2f}", f"{result.peak_accel_mps2:.4f}", "-"))
    for k in scenarios:
        chosen = draw_scenarios(study, k, seed=0)
        times, robust = [], None
        for _ in range(repeat):
            robust = solve_robust(problem, chosen, transcription=transcription, nominal=r_sqp)
            times.append(robust.stats.solve_time_s)
        assert robust is not None
        it = robust.stats.iterations
        rows.append(("robust, IPOPT", str(k), str(it), f"{min(times):.3f}", f"{1e3 * min(times) / max(it, 1):.1f}",
                     f"{robust.build_time_s:.2f}", f"{min(times) / min(t_ip):.2f}",
                     f"{robust.nominal_peak_accel_mps2:.4f}", f"{robust.nominal.peak_accel_mps2:.4f}"))
    print(f"Solve time, RK4 multiple shooting N = {n}, powered phase, {STUDY.name}, scenarios seed 0:")
    print(table(rows))


def _stacked(n: int, counts: list[int], compile_max: int) -> None:
    problem = LaunchProblem(braking=False)
    nlp = LaunchNLP(problem, MultipleShooting(n), compiled=False)
    family, _ = interval_stage(nlp.powered, nlp._ip, nlp.decision.s_px, nlp.decision.s_pus, differentiable=False)
    fn = family.fn
    nx, nu, nc = fn.size1_in(0), fn.size1_in(1), fn.size1_in(3)
    rows = [("K", "stage X", "rows", "C lines", "gcc -O1 [s]")]
    cc = os.environ.get("CC", "gcc")
    for k in counts:
        X, U = ca.SX.sym("X", k * nx), ca.SX.sym("U", nu)
        P, c = ca.SX.sym("P", k * PROBLEM_VECTOR.size), ca.SX.sym("c", nc)
        parts = [fn(X[i * nx:(i + 1) * nx], U, P[i * PROBLEM_VECTOR.size:(i + 1) * PROBLEM_VECTOR.size], c)
                 for i in range(k)]
        rows_k = ca.vertcat(*(p[0] for p in parts))
        objective = sum(p[1] for p in parts) / k
        stacked = StageFamily.build(f"stacked{k}", X, U, P, c, rows_k, objective, differentiable=False)
        with tempfile.TemporaryDirectory() as folder:
            gen = ca.CodeGenerator(f"stacked{k}.c", {"with_header": False})
            for f in (stacked.fn, stacked.jac, stacked.grad, stacked.hess):
                gen.add(f)
            source = Path(folder) / f"stacked{k}.c"
            gen.generate(str(Path(folder)) + os.sep)
            lines = sum(1 for _ in source.open())
            compile_s = "-"
            if k <= compile_max:
                start = time.perf_counter()
                subprocess.run([cc, "-O1", "-fPIC", "-shared", str(source), "-o", str(Path(folder) / "s.so")],
                               check=True)
                compile_s = f"{time.perf_counter() - start:.1f}"
        rows.append((str(k), str(k * nx), str(int(rows_k.numel())), f"{lines:,}", compile_s))
    print("The stacked alternative: the powered interval's stage for K scenarios sharing the control, with the SQP's "
          "derivatives:")
    print(table(rows))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-N", type=int, default=100)
    parser.add_argument("--scenarios", type=int, nargs="+", default=[1, 3, 5])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--stacked", type=int, nargs="*", default=[1, 2, 3, 5])
    parser.add_argument("--compile-max", type=int, default=2, help="compile the stacked stages up to this K")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    _solves(args.N, args.scenarios, args.repeat)
    if args.stacked:
        _stacked(args.N, args.stacked, args.compile_max)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

