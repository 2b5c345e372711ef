"""Speed of ``catapult.optimal_control`` on the full 6-DOF model: set-up, solve, warm re-solve, sweep, solvers.

Run from the repository root::

    .venv/bin/python benchmarks/bench_optimal_control.py [-N 100] [--transcription radau] [--degree 3]
                                                         [--no-fatrop] [--no-sweep] [--sqp N] [--qp]

On the default catapult and the default problem (minimal peak acceleration with a small jerk weight, thrust
from zero within its slew rate, gaps in [2, 30] mm, braking phase included), ``N`` powered intervals:

1. set-up: building the NLP (:class:`~catapult.optimal_control.nlp.LaunchNLP`, its stage functions loaded
   compiled from the cache) and the solver -- target 0.15 s;
2. the cold solve from the constant-acceleration guess -- target 0.25 s (IPOPT);
3. a warm-started re-solve of the same NLP for a new target speed (+0.5 m/s; the previous solution,
   time-scaled, with IPOPT's warm-start options) -- target 0.06 s; building the warm-start solver instance is
   reported apart;
4. the 13-point sweep ``target_speed = 12:24:13`` over the default powered length, each point warm-started
   from the previous one -- target 2 s (solver time; the wall time with set-up is reported too);
5. steps 1-3 again with fatrop;
6. the peer: a CasADi Opti script written here (:func:`opti_peer`, multiple shooting RK4 on the exported
   ``cart_ode``, IPOPT), set-up, cold and warm (+0.5 m/s) against the toolkit on the same problem without the
   braking phase (which the peer lacks), the optima compared (relative difference printed); the same with
   rockit (:func:`rockit_peer`) when it is installed (the ``bench`` extra);
7. with ``--vm``: steps 1-3 with the stage functions on CasADi's virtual machine (``Solver(compiled=False)``);
8. with ``--growth``: the cold solve at N = 50, 100, 200, 400 and the exponent ``p`` of ``time ~ N^p`` fitted
   by least squares on the logarithms (1 is linear in N);
9. with ``--sqp N``: steps 1-3 with the SQP (``SolverChoice.SQP``: sqpmethod + HPIPM) and with IPOPT on the same
   ``MultipleShooting(N)`` NLP, braking included, and their optima compared (on the virtual machine with
   ``--vm``);
10. with ``--qp``: HPIPM's iterations and process time on the SQP's QP at the guess and at the optimum under
    three sets of residual tolerances (:func:`bench_qp_tolerances`);
11. with ``--sweep-command``: the README's sweep as a whole command, ``catapult optimize --sweep
    target_speed=12:24:13 --out DIR`` in a fresh process (start-up, NLP, every point, table and figure), wall
    and process time, its exit code and the sum of its points' iterations -- target 3 s warm; with
    ``--against DIR`` the same command of another checkout of the toolkit (``DIR`` its root, imported first on
    ``PYTHONPATH``) in the same run, alternating, and the ratio of the two (:func:`bench_sweep_command`).

The stage libraries are built on the first run into the compiled-function cache (printed on stderr with
their build time); run once to warm the cache before reading the figures.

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
    Objective,
    Solver,
    SolverChoice,
    SolverFailed,
    TranscriptionChoice,
    Unpacked,
    sweep,
)
from catapult.optimal_control.optimizer import make_solver  # noqa: E402
from catapult.optimal_control.transcription import RK4_MIDPOINT_WEIGHTS  # noqa: E402

Transcription = DirectCollocation | MultipleShooting
#: Issue targets at N = 100 (braking included): cold, converged warm re-solve (+0.5 m/s), one real-time step, the
#: 13-point sweep (solver time; the issue bounds the whole warm command at 3 s).
TARGETS_S = {"setup": 0.15, "solve": 0.25, "warm": 0.10, "update": 0.03, "sweep": 3.0}
#: Increase of the target speed for the warm re-solve [m/s].
WARM_STEP_MPS = 0.5



def _row(step: str, solver: str, seconds: float, iterations: str, target: float | None) -> tuple[str, ...]:
    met = "" if target is None else ("yes" if seconds <= target else "NO")
    return (step, solver, f"{seconds:.3f}", iterations, "" if target is None else f"{target:g}", met)


def bench_solver(choice: SolverChoice, transcription: Transcription, *, compiled: bool | None = None,
                 repeat: int = 1, tag: str = "", results: list | None = None) -> list[tuple[str, ...]]:
    """Set-up, cold solve and warm re-solve with one solver (cold and warm ``repeat`` times: min, median);
    ``tag`` is appended to the solver's label, the last cold and warm results to ``results``."""
    problem = LaunchProblem()
    label = choice.value + (", virtual machine" if compiled is False else "") + tag
    start = time.perf_counter()
    optimizer = LaunchOptimizer(problem, transcription, Solver(choice=choice, compiled=compiled))
    setup = time.perf_counter() - start
    colds = [optimizer.solve() for _ in range(repeat)]
    cold = colds[-1]
    new = problem.replace(target_speed_mps=problem.target + WARM_STEP_MPS)
    warms = [optimizer.solve(new, warm_start=cold) for _ in range(repeat)]
    warm = warms[-1]
    if results is not None:
        results.append((cold, warm))
    print(f"  {label}: peak {cold.peak_accel_mps2:.6f} m/s^2 ({cold.status}); re-solve at {new.target:g} m/s: "
          f"peak {warm.peak_accel_mps2:.6f} m/s^2 ({warm.status})", flush=True)

    def spread(results: list) -> tuple[float, str]:
        times = [r.stats.solve_time_s for r in results]
        note = f" (median {statistics.median(times):.3f})" if len(times) > 1 else ""
        return min(times), note

    cold_s, cold_note = spread(colds)
    warm_s, warm_note = spread(warms)
    rows = [
        _row("set-up (NLP + solver)", label, setup, "", TARGETS_S["setup"]),
        _row(f"cold solve, min of {repeat}{cold_note}", label, cold_s, str(cold.stats.iterations), TARGETS_S["solve"]),
        _row(f"warm re-solve, target +{WARM_STEP_MPS:g} m/s, min of {repeat}{warm_note}", label, warm_s,
             str(warm.stats.iterations), TARGETS_S["warm"]),
    ]
    if warms[0].stats.setup_time_s > 0:
        rows.append(_row("  building the warm-start instance", label, warms[0].stats.setup_time_s, "", None))
    return rows


def bench_sqp(N: int, repeat: int, *, compiled: bool | None = None) -> list[tuple[str, ...]]:
    """The SQP (sqpmethod + HPIPM) and IPOPT on one multiple-shooting NLP (RK4, braking included) at ``N``:
    set-up, cold and warm with each, and the relative differences of their optima's peak accelerations."""
    transcription = MultipleShooting(N=N)
    rows, results = [], []
    for choice in (SolverChoice.SQP, SolverChoice.IPOPT):
        rows += bench_solver(choice, transcription, compiled=compiled, repeat=repeat, tag=f", MS N = {N}",
                             results=results)
    (sqp_cold, sqp_warm), (ipopt_cold, ipopt_warm) = results
    for kind, a, b in (("cold", sqp_cold, ipopt_cold), ("warm", sqp_warm, ipopt_warm)):
        print(f"  SQP vs IPOPT, {kind}: peak {a.peak_accel_mps2:.9f} vs {b.peak_accel_mps2:.9f} m/s^2, relative "
              f"difference {(a.peak_accel_mps2 - b.peak_accel_mps2) / b.peak_accel_mps2:.1e}; KKT residual "
              f"{a.stats.kkt_residual:.1e} vs {b.stats.kkt_residual:.1e}", flush=True)
    return rows


def bench_update(transcription: Transcription, repeat: int) -> list[tuple[str, ...]]:
    """The real-time update (:meth:`~catapult.optimal_control.LaunchOptimizer.update`): 1, 2 and 3 full SQP steps
    from the cold optimum to the target +0.5 m/s, against the converged warm re-solve there: the solver's time
    (min of ``repeat``), the whole call's, the constraint violation and the peak's distance to the converged one."""
    problem = LaunchProblem()
    optimizer = LaunchOptimizer(problem, transcription)
    cold = optimizer.solve()
    new = problem.replace(target_speed_mps=problem.target + WARM_STEP_MPS)
    converged = optimizer.solve(new, warm_start=cold)
    rows = []
    for steps in (1, 2, 3):
        optimizer.update(new, cold, steps=steps)  # a first call (the real-time functions built once)
        calls, updates = [], []
        for _ in range(repeat):
            start = time.perf_counter()
            updates.append(optimizer.update(new, cold, steps=steps))
            calls.append(time.perf_counter() - start)
        last = updates[-1]
        gap = abs(last.peak_accel_mps2 - converged.peak_accel_mps2)
        print(f"  update, {steps} step(s): violation {last.stats.constraint_violation:.1e}, KKT residual "
              f"{last.stats.kkt_residual:.1e}, peak {gap:.1e} m/s^2 from the converged one "
              f"({last.stats.return_status})", flush=True)
        quick = []
        for _ in range(repeat):
            start = time.perf_counter()
            optimizer.update(new, cold, steps=steps, assess=False)
            quick.append(time.perf_counter() - start)
        rows += [_row(f"real-time update, {steps} SQP step(s): the solver, min of {repeat}", "sqp",
                      min(u.stats.solve_time_s for u in updates), str(last.stats.iterations),
                      TARGETS_S["update"] if steps == 1 else None),
                 _row("  the whole update() call (result and its KKT check included)", "sqp", min(calls), "", None),
                 _row("  the whole call with assess=False (no KKT check)", "sqp", min(quick), "", None)]
    # the same one step split in its two phases (catapult.optimal_control.realtime): the preparation at the
    # previous optimum (Jacobian, gradient, convexified Hessian), then the feedback once the new target is known
    # (one structured QP, the new point's rows); its solver time is the latency a controller sees
    prepared = [optimizer.prepare(cold, new) for _ in range(repeat)]
    fed, calls = [], []
    for p in prepared:
        start = time.perf_counter()
        fed.append(p.feedback(new, assess=False))
        calls.append(time.perf_counter() - start)
    rows += [_row(f"real-time step, preparation (prepare), min of {repeat}", "sqp",
                  min(p.preparation_time_s for p in prepared), "", None),
             _row("  its feedback (PreparedUpdate.feedback): the QP and the new point's rows", "sqp",
                  min(f.stats.solve_time_s for f in fed), "1", TARGETS_S["update"]),
             _row("  the whole feedback() call with assess=False (result included)", "sqp", min(calls), "", None)]
    one = optimizer.update(new, cold)
    print(f"  feedback: violation {fed[-1].stats.constraint_violation:.1e} (update's one step: "
          f"{one.stats.constraint_violation:.1e})", flush=True)
    return rows


def bench_qp_tolerances(N: int, repeat: int) -> list[tuple[str, ...]]:
    """HPIPM's interior-point iterations and process time on two QPs of the default problem's SQP (at the
    constant-acceleration guess and at the optimum), with every residual tolerance at 1e-8, with the
    complementarity's at 1e-7 (:data:`~catapult.optimal_control.sqp.HPIPM_OPTIONS`) and with all at 1e-7."""
    import casadi as ca

    from catapult.optimal_control.guess import initial_guess
    from catapult.optimal_control.realtime import RealTimeIteration
    from catapult.optimal_control.result import RawSolution
    from catapult.optimal_control.sqp import qp_options

    problem = LaunchProblem()
    optimizer = LaunchOptimizer(problem, MultipleShooting(N=N))
    best = optimizer.solve()
    nlp, p, scales = optimizer.nlp, optimizer.nlp.parameters(problem), best.raw.scales
    lbx, ubx, lbg, ubg = nlp.bounds(problem, scales)
    iteration = RealTimeIteration(nlp)
    zeros = np.zeros(nlp.n_g)
    points = {"guess": RawSolution(initial_guess(nlp, problem, scales), zeros, np.zeros(nlp.n_w), zeros, scales),
              "optimum": best.raw}
    variants = {"all 1e-8": {"res_m_max": 1e-8}, "complementarity 1e-7 (default)": {},
                "all 1e-7": {"res_g_max": 1e-7, "res_b_max": 1e-7, "res_d_max": 1e-7, "res_m_max": 1e-7}}
    rows = []
    for where, raw in points.items():
        d = iteration.linearise(raw, p)
        for name, hpipm in variants.items():
            sparsity = {"h": iteration.hessian.sparsity_out(0), "a": iteration.jac_fg.sparsity_out(3)}
            qp = ca.conic("qp", "hpipm", sparsity, qp_options(nlp, hpipm))
            start = time.process_time()
            for _ in range(repeat):
                qp(h=d["h"], g=d["grad"], a=d["jac"], lbx=lbx - raw.w, ubx=ubx - raw.w, lba=lbg - d["rows"],
                   uba=ubg - d["rows"])
            rows.append(_row(f"QP at the {where}, HPIPM {name} (process time)", "sqp",
                             (time.process_time() - start) / repeat, str(qp.stats()["iter_count"]), None))
    return rows


def bench_stages(N: int) -> list[tuple[str, ...]]:  # printed only: no timed rows
    """The size of each kind of stage at ``N`` (RK4 multiple shooting, braking included): its rows, variables, and
    the SX instructions of its function, Jacobian and Lagrangian Hessian, and how many stages of it the NLP has.
    Instructions times stages is what one evaluation of the NLP's derivatives costs, before compilation."""
    from catapult.optimal_control.nlp import LaunchNLP

    nlp = LaunchNLP(LaunchProblem(), MultipleShooting(N=N), compiled=False)
    for use in nlp.assembly.uses:
        family = use.family
        counts = {name: getattr(family, name).n_instructions() for name in ("fn", "jac", "hess")}
        n = int(use.columns.shape[1])
        print(f"  {family.name}: {family.n_rows} rows, {family.n_vars} variables, x {n}; instructions fn "
              f"{counts['fn']:,}, Jacobian {counts['jac']:,}, Hessian {counts['hess']:,} "
              f"({counts['hess'] * n:,} over its stages)", flush=True)
    return []


def bench_sweep(transcription: Transcription) -> list[tuple[str, ...]]:
    """The 13-point target-speed sweep over the default powered length."""
    problem = LaunchProblem()
    result = sweep(problem.config, target_speeds=np.linspace(12.0, 24.0, 13),
                   powered_lengths=[problem.config.track.powered_length_m], transcription=transcription)
    solver = make_solver(None, transcription).choice.value
    print(result.table(), flush=True)
    solved = sum(p.success for p in result.points)
    iterations = sum(p.iterations for p in result.points)
    failed = [f"{p.target_speed_mps:g} m/s: {p.status}" for p in result.points if not p.success]
    if failed:
        print("  not solved: " + "; ".join(failed), flush=True)
    return [
        _row(f"sweep 12:24:13 ({solved}/13 solved), solver time", solver, result.solve_time_s, str(iterations),
             TARGETS_S["sweep"]),
        _row("sweep, wall time with set-up", solver, result.wall_time_s, "", None),
    ]


def _sweep_command(root: Path, out: Path) -> tuple[float, float, int, int]:
    """One ``catapult optimize --sweep target_speed=12:24:13 --out out`` with the package of ``root``: wall time,
    process time (the child's user + system) [s], exit code, and the iterations of its points (sweep.json)."""
    import json
    import resource
    import shutil
    import subprocess

    shutil.rmtree(out, ignore_errors=True)
    env = {**os.environ, "PYTHONPATH": str(root)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "catapult.cli.optimize", "--sweep", "target_speed=12:24:13",
                           "--out", str(out)], env=env, cwd=root, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    points = json.loads((out / "sweep.json").read_text())["points"] if (out / "sweep.json").exists() else []
    return wall, cpu, done.returncode, sum(int(p["iterations"]) for p in points)


def bench_sweep_command(against: Path | None, repeat: int) -> list[tuple[str, ...]]:
    """The README's sweep as a whole command (this checkout, and ``against`` alternating with it): medians of
    ``repeat`` runs after one warm-up run each (the compiled-function cache and the page cache warm)."""
    import tempfile

    roots = [("this checkout", ROOT)] + ([("--against", against.resolve())] if against is not None else [])
    runs: dict[str, list[tuple[float, float, int, int]]] = {name: [] for name, _ in roots}
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(repeat + 1):
            for name, root in roots:
                runs[name].append(_sweep_command(root, Path(folder) / "sweep"))
    rows, medians = [], {}
    for name, _ in roots:
        kept = runs[name][1:]  # the first run of each warms up
        wall, cpu = statistics.median(r[0] for r in kept), statistics.median(r[1] for r in kept)
        medians[name] = (wall, cpu)
        print(f"  sweep command, {name}: wall {[round(r[0], 2) for r in kept]} s, process "
              f"{[round(r[1], 2) for r in kept]} s, exit {kept[-1][2]}, {kept[-1][3]} iterations", flush=True)
        rows.append(_row(f"sweep 12:24:13, whole command ({name}), exit {kept[-1][2]}, wall", "sqp", wall,
                         str(kept[-1][3]), TARGETS_S["sweep"]))
        rows.append(_row(f"  the same, process time ({name})", "sqp", cpu, "", None))
    if against is not None:
        (wall, cpu), (wall0, cpu0) = medians["this checkout"], medians["--against"]
        rows.append((f"  this checkout / --against: wall {wall / wall0:.2f}, process {cpu / cpu0:.2f}", "", "", "",
                     "", ""))
    return rows


def bench_growth(make, sizes: tuple[int, ...] = (50, 100, 200, 400), repeat: int = 3) -> list[tuple[str, ...]]:
    """Cold solves at several N and the fitted exponent of ``time ~ N^p``."""
    problem = LaunchProblem()
    rows, times = [], []
    for n in sizes:
        optimizer = LaunchOptimizer(problem, make(n))  # the default solver of the transcription
        results = [optimizer.solve() for _ in range(repeat)]
        best = min(r.stats.solve_time_s for r in results)
        per_it = best / max(1, results[-1].stats.iterations)
        times.append(best)
        rows.append(_row(f"growth: cold solve at N = {n} ({1e3 * per_it:.1f} ms per iteration)",
                         optimizer.solver.choice.value, best, str(results[-1].stats.iterations), None))
        print(f"  N = {n}: cold {best:.3f} s, {results[-1].stats.iterations} iterations", flush=True)
    exponent = float(np.polyfit(np.log(sizes), np.log(times), 1)[0])
    print(f"  fitted exponent of the cold solve time in N: {exponent:.2f}", flush=True)
    rows.append(_row(f"growth: fitted exponent p of time ~ N^p = {exponent:.2f}", "", 0.0, "", None))
    return rows


# -- the peer: what a trajectory-optimisation user would write with CasADi Opti on the exported model --------

#: IPOPT's options of both peers (the toolkit's tolerance; otherwise IPOPT's defaults, MUMPS).
PEER_IPOPT = {"print_time": False, "ipopt": {"tol": 1e-8, "print_level": 0, "sb": "yes", "max_iter": 500}}


def peer_guess(problem: LaunchProblem, N: int, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """The peers' start: the constant-acceleration launch at the rest attitude.

    Returns the states (12 x N+1), the scaled thrust (N+1, zero at the start), the duration [s] and the
    acceleration [m/s^2].
    """
    from catapult.model.point_mass import PointMassLaunch
    from catapult.optimal_control.layouts import POWERED_Z

    c, lim = problem.config, problem.limits()
    pair = PointMassLaunch.from_config(c)
    accel = pair.constant_acceleration(lim.target_speed_mps, lim.powered_length_m)
    duration = lim.target_speed_mps / accel
    thrust = float(np.clip(pair.mass_kg * accel - pair.uav_thrust_N, 0.0, lim.max_force_N))
    t = np.linspace(0.0, duration, N + 1)
    x0 = np.tile(rest[:, None], (1, N + 1))
    x0[POWERED_Z.index("x_f")], x0[POWERED_Z.index("U")] = 0.5 * accel * t**2, accel * t
    return x0, np.r_[0.0, np.full(N, thrust / lim.max_force_N)], duration, accel


def opti_peer(problem: LaunchProblem, N: int, *, repeat: int = 1, substeps: int = 2, between: bool = False,
              initial: Unpacked | None = None) -> dict[str, object]:
    """A competent CasADi Opti script on the exported ``cart_ode`` (interpreted, ``compiled=False``).

    Multiple shooting with RK4 (``substeps`` steps per interval) over the powered phase alone (the peer has no
    braking phase; the toolkit's optimum it is compared with is solved with ``braking=False``): states the 12 of
    ``cart_ode`` and the thrust ``F`` (scaled by ``motor.max_force_N``), control its rate (scaled by the slew
    limit), free duration ``T`` and the peak epigraph ``a_peak``. The same bounds as far as they map: ``F`` in ``[0,
    F_max]`` from ``F(0) = 0``, ``|dF/dt| <= slew``, ``F v <= P_max``, the four gaps in ``[min, max]``, the UAV's
    longitudinal acceleration, the hook force, ``a <= a_peak`` at every node; at the release speed = target,
    position <= powered length. Objective ``a_peak + w_jerk int (dF/dt / 1 kN)^2 dt`` (the default weights). With
    ``between``, the path constraints also hold between the nodes where the toolkit's
    :class:`~catapult.optimal_control.MultipleShooting` puts them: at the midpoint of every RK4 step (on the step's
    dense output, :data:`~catapult.optimal_control.transcription.RK4_MIDPOINT_WEIGHTS`) and at the ends of the steps
    inside an interval, so
    that the script and ``MultipleShooting(N, steps=substeps)`` transcribe the same NLP; with ``initial`` (the
    unpacked solution of that toolkit transcription, ``LaunchNLP.unpack``) the cold solves start from its nodes,
    thrust rates, duration and peak. IPOPT with MUMPS, tolerance 1e-8, started (without ``initial``) from the
    constant-acceleration launch at the rest attitude, solved ``repeat + 1`` times (the first builds the solver);
    the warm re-solve (target +0.5 m/s, an Opti parameter) from the previous primal and dual solution with IPOPT's
    warm-start options and ``mu_init`` 1e-5 (a second solver instance, built at its first solve).
    """
    import casadi as ca

    from catapult.model.equilibrium import initial_state
    from catapult.model.parameters import model_vector
    from catapult.runtime.functions import load

    start = time.perf_counter()
    c, lim = problem.config, problem.limits()
    ode, outputs = load("cart_ode", compiled=False), load("cart_outputs", compiled=False)
    p = ca.DM(model_vector(c))
    uav_thrust = c.launch.uav_thrust_N
    weight = dict(problem.objective).get(Objective.JERK, 0.0)
    x_sym, f_sym = ca.SX.sym("x", 12), ca.SX.sym("F")
    u = ca.vertcat(f_sym, uav_thrust)
    xdot = ode(x_sym, u, p)
    o = outputs.call({"x": x_sym, "u": u, "p": p})
    speed = o["track"][1]
    path = ca.Function("path", [x_sym, f_sym], [ca.vertcat(
        o["gaps"], o["uav_accel"][0], ca.sumsqr(o["attachment_wrench"][:3]), f_sym * speed,
        ca.jtimes(speed, x_sym, xdot))])
    release = ca.Function("release", [x_sym], [ca.vertcat(o["track"][1], o["track"][0])])
    rhs = ca.Function("rhs", [x_sym, f_sym], [xdot])

    opti = ca.Opti()
    X, Fs, Ws = opti.variable(12, N + 1), opti.variable(1, N + 1), opti.variable(1, N)
    T, a_peak = opti.variable(), opti.variable()
    target = opti.parameter()
    F, W = Fs * lim.max_force_N, Ws * lim.max_slew_Nps
    h = T / N / substeps
    inside = []  # (x, F) between the nodes where the path constraints hold too (``between``)
    for k in range(N):
        x, f = X[:, k], F[k]
        for step in range(substeps):  # RK4 on (x, F) with dF/dt = W[k] constant over the interval
            k1 = rhs(x, f)
            k2 = rhs(x + h / 2 * k1, f + h / 2 * W[k])
            k3 = rhs(x + h / 2 * k2, f + h / 2 * W[k])
            k4 = rhs(x + h * k3, f + h * W[k])
            x_end, f_end = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), f + h * W[k]
            if between:
                # the step's dense output at its middle (RK4_MIDPOINT_WEIGHTS, as MultipleShooting has it)
                b1, b2, b3, b4 = RK4_MIDPOINT_WEIGHTS
                inside.append((x + h * (b1 * k1 + b2 * k2 + b3 * k3 + b4 * k4), (f + f_end) / 2))
                if step < substeps - 1:
                    inside.append((x_end, f_end))
            x, f = x_end, f_end
        opti.subject_to(X[:, k + 1] == x)
        opti.subject_to(Fs[k + 1] == f / lim.max_force_N)
    rest = initial_state(c)
    opti.subject_to(X[:, 0] == rest)
    opti.subject_to(Fs[0] == 0)
    opti.subject_to(opti.bounded(0, Fs, 1))
    opti.subject_to(opti.bounded(-1, Ws, 1))
    opti.subject_to(opti.bounded(0.05, T, 10.0))
    for x, f in [(X[:, k], F[k]) for k in range(N + 1)] + inside:
        g = path(x, f)
        opti.subject_to(opti.bounded(lim.min_gap_m, g[:4], lim.max_gap_m))
        opti.subject_to(g[4] <= lim.max_uav_accel_mps2)
        opti.subject_to(g[5] <= lim.max_hook_force_N**2)
        opti.subject_to(g[6] <= lim.max_power_W)
        opti.subject_to(g[7] <= a_peak)
    end = release(X[:, N])
    opti.subject_to(end[0] == target)
    opti.subject_to(end[1] <= lim.powered_length_m)
    opti.minimize(a_peak + weight * ca.sum2(W**2 / 1e6) * (T / N))
    options = PEER_IPOPT

    def guess() -> None:
        x0, f0, duration, accel = peer_guess(problem, N, rest)
        rates = np.zeros(N)
        if initial is not None:
            x0, f0 = initial.powered_z[:, :12].T, initial.powered_z[:, 12] / lim.max_force_N
            duration, accel, rates = initial.duration_s, initial.peak_accel_mps2, initial.thrust_rate / lim.max_slew_Nps
        opti.set_initial(X, x0)
        opti.set_initial(Fs, f0)
        opti.set_initial(Ws, rates)
        opti.set_initial(T, duration)
        opti.set_initial(a_peak, accel)

    opti.solver("ipopt", options)
    opti.set_value(target, lim.target_speed_mps)
    setup = time.perf_counter() - start
    colds = []  # the first includes Opti building its nlpsol (lazily, at the first solve)
    for _ in range(repeat + 1):
        guess()
        t0 = time.perf_counter()
        sol = opti.solve()
        colds.append(time.perf_counter() - t0)
    cold_iterations = int(sol.stats()["iter_count"])
    peak = float(sol.value(a_peak))
    solution = {"X": sol.value(X), "F": sol.value(F), "W": sol.value(W), "T": float(sol.value(T)), "a_peak": peak}
    x_opt, lam_opt = sol.value(opti.x), sol.value(opti.lam_g)
    t0 = time.perf_counter()
    opti.solver("ipopt", {**options, "ipopt": {**options["ipopt"], "warm_start_init_point": "yes", "mu_init": 1e-5,
                                               "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9}})
    opti.set_value(target, lim.target_speed_mps + 0.5)
    warm_setup = time.perf_counter() - t0
    warms = []  # the first includes building the warm-start instance
    for _ in range(repeat + 1):
        opti.set_initial(opti.x, x_opt)
        opti.set_initial(opti.lam_g, lam_opt)
        t0 = time.perf_counter()
        again = opti.solve()
        warms.append(time.perf_counter() - t0)
    return {"setup": setup, "cold": colds, "warm": warms, "warm_setup": warm_setup, "peak": peak, "solution": solution,
            "warm_peak": float(again.value(a_peak)), "cold_iterations": cold_iterations,
            "warm_iterations": int(again.stats()["iter_count"])}


def rockit_peer(problem: LaunchProblem, N: int, *, repeat: int = 1, substeps: int = 2) -> dict[str, object]:
    """The same problem as :func:`opti_peer`, written with rockit (``pip install -e '.[bench]'``).

    ``rockit.Ocp`` with a free final time, ``MultipleShooting(N, M=substeps, intg="rk")``, the same states,
    scaling, constraints (path constraints on the control grid), objective, guess and IPOPT options. rockit's
    public interface warm-starts the primal values only (``set_initial`` from the sampled solution); the
    warm re-solve keeps IPOPT's cold-start options, since a warm-start point without multipliers would hurt.
    """
    import casadi as ca
    from rockit import FreeTime, MultipleShooting, Ocp

    from catapult.model.equilibrium import initial_state
    from catapult.model.parameters import model_vector
    from catapult.runtime.functions import load

    start = time.perf_counter()
    c, lim = problem.config, problem.limits()
    ode, outputs = load("cart_ode", compiled=False), load("cart_outputs", compiled=False)
    p = ca.DM(model_vector(c))
    weight = dict(problem.objective).get(Objective.JERK, 0.0)
    rest = initial_state(c)
    x0, f0, duration, accel = peer_guess(problem, N, rest)
    ocp = Ocp(T=FreeTime(duration))
    x, fs, ws = ocp.state(12), ocp.state(), ocp.control()
    a_peak, target = ocp.variable(), ocp.parameter()
    f = fs * lim.max_force_N
    u = ca.vertcat(f, c.launch.uav_thrust_N)
    xdot = ode(x, u, p)
    ocp.set_der(x, xdot)
    ocp.set_der(fs, ws * lim.max_slew_Nps / lim.max_force_N)
    o = outputs.call({"x": x, "u": u, "p": p})
    speed = o["track"][1]
    ocp.subject_to(ocp.at_t0(x) == rest)
    ocp.subject_to(ocp.at_t0(fs) == 0)
    ocp.subject_to(0 <= (fs <= 1))
    ocp.subject_to(-1 <= (ws <= 1))
    ocp.subject_to(0.05 <= (ocp.T <= 10.0))
    ocp.subject_to(lim.min_gap_m <= (o["gaps"] <= lim.max_gap_m))
    ocp.subject_to(o["uav_accel"][0] <= lim.max_uav_accel_mps2)
    ocp.subject_to(ca.sumsqr(o["attachment_wrench"][:3]) <= lim.max_hook_force_N**2)
    ocp.subject_to(f * speed <= lim.max_power_W)
    ocp.subject_to(ca.jtimes(speed, x, xdot) <= a_peak)
    ocp.subject_to(ocp.at_tf(o["track"][1]) == target)
    ocp.subject_to(ocp.at_tf(o["track"][0]) <= lim.powered_length_m)
    ocp.add_objective(a_peak + weight * ocp.integral((ws * lim.max_slew_Nps / 1e3) ** 2))
    ocp.solver("ipopt", PEER_IPOPT)
    ocp.method(MultipleShooting(N=N, M=substeps, intg="rk"))

    def guess() -> None:
        ocp.set_initial(x, x0)
        ocp.set_initial(fs, f0)
        ocp.set_initial(ws, 0.0)
        ocp.set_initial(ocp.T, duration)
        ocp.set_initial(a_peak, accel)

    ocp.set_value(target, lim.target_speed_mps)
    setup = time.perf_counter() - start
    colds = []
    for _ in range(repeat + 1):
        guess()
        t0 = time.perf_counter()
        sol = ocp.solve()
        colds.append(time.perf_counter() - t0)
    cold_iterations = int(sol.stats["iter_count"])
    peak = float(sol.value(a_peak))
    ocp.set_value(target, lim.target_speed_mps + 0.5)
    warms = []
    for _ in range(repeat + 1):
        for var in (x, fs):
            ocp.set_initial(var, sol.sample(var, grid="control")[1].T)
        ocp.set_initial(ws, sol.sample(ws, grid="control")[1][:-1].T)
        ocp.set_initial(ocp.T, sol.value(ocp.T))
        ocp.set_initial(a_peak, peak)
        t0 = time.perf_counter()
        again = ocp.solve()
        warms.append(time.perf_counter() - t0)
    return {"setup": setup, "cold": colds, "warm": warms, "peak": peak, "warm_peak": float(again.value(a_peak)),
            "cold_iterations": cold_iterations, "warm_iterations": int(again.stats["iter_count"])}


def same_transcription(N: int, substeps: int = 2) -> list[tuple[str, ...]]:
    """One NLP written twice: the toolkit's ``MultipleShooting(N, steps=substeps)`` and the Opti script with
    ``between=True``. Each is solved cold from its constant-acceleration guess; then the toolkit starts from the
    script's optimum (``LaunchOptimizer.solve(initial=...)``), and the script from the toolkit's (primal values
    only). Returns the rows of the table.

    The launch problem has nearby local optima (measured: two at N = 20 that differ by 1.7e-3), so two solvers
    started alike can stop at different ones. The same optimum is the check that the NLPs are the same: the
    toolkit, started from the script's optimum, must end there (peaks to 1e-6 relative).
    """
    problem = LaunchProblem(braking=False)
    optimizer = LaunchOptimizer(problem, MultipleShooting(N=N, steps=substeps), Solver(compiled=False))
    ours = optimizer.solve()
    peer = opti_peer(problem, N, repeat=0, substeps=substeps, between=True)
    sol = peer["solution"]
    start = optimizer.nlp.unpack(ours.raw.w, ours.raw.scales)
    start = Unpacked(**{**vars(start), "powered_z": np.column_stack([sol["X"].T, np.ravel(sol["F"])]),
                        "thrust_rate": np.ravel(sol["W"]), "duration_s": sol["T"], "peak_accel_mps2": sol["a_peak"]})
    again = optimizer.solve(initial=start)
    back = opti_peer(problem, N, repeat=0, substeps=substeps, between=True,
                     initial=optimizer.nlp.unpack(ours.raw.w, ours.raw.scales))
    mine, theirs, from_theirs = ours.peak_accel_mps2, float(peer["peak"]), again.peak_accel_mps2
    same = abs(from_theirs - theirs) / abs(theirs)
    print(f"  same NLP: Opti from the toolkit's optimum (primal values only) {float(back['peak']):.9f} "
          f"({back['cold_iterations']} iterations)", flush=True)
    print(f"  same NLP (RK4 x {substeps} multiple shooting, N = {N}): toolkit cold peak {mine:.9f}, Opti cold "
          f"{theirs:.9f} ({abs(mine - theirs) / abs(theirs):.2e} apart: two local optima); the toolkit from the "
          f"Opti optimum {from_theirs:.9f} ({same:.2e} from it, {again.stats.iterations} iterations)", flush=True)
    label = f"same NLP (RK4 x {substeps} multiple shooting, N = {N}, path constraints between the nodes too)"
    return [
        (f"{label}: toolkit cold, peak [m/s^2]", "toolkit", f"{mine:.9f}", str(ours.stats.iterations), "", ""),
        ("  Opti cold, peak [m/s^2] (relative to the toolkit's)", "opti",
         f"{theirs:.9f} ({abs(mine - theirs) / abs(theirs):.1e})", str(peer["cold_iterations"]), "", ""),
        ("  toolkit from the Opti optimum, peak [m/s^2] (relative to Opti's)", "toolkit",
         f"{from_theirs:.9f} ({same:.1e})", str(again.stats.iterations), "1e-6", "yes" if same <= 1e-6 else "NO"),
        ("  Opti from the toolkit's optimum, primal values only, peak [m/s^2] (relative to the toolkit's)", "opti",
         f"{float(back['peak']):.9f} ({abs(float(back['peak']) - mine) / abs(mine):.1e})",
         str(back["cold_iterations"]), "", ""),
    ]


def bench_peer(transcription: Transcription, N: int, repeat: int, *, with_rockit: bool = True
               ) -> list[tuple[str, ...]]:
    """The toolkit (powered phase alone, ``braking=False``) against :func:`opti_peer` and :func:`rockit_peer`,
    same target and N."""
    problem = LaunchProblem(braking=False)
    start = time.perf_counter()
    optimizer = LaunchOptimizer(problem, transcription)  # the default solver of the transcription
    setup = time.perf_counter() - start
    colds = [optimizer.solve() for _ in range(repeat)]
    new = problem.replace(target_speed_mps=problem.target + 0.5)
    warms = [optimizer.solve(new, warm_start=colds[-1]) for _ in range(repeat)]
    try:
        peer = opti_peer(problem, N, repeat=repeat)
    except RuntimeError as exc:  # Opti raises when IPOPT does not converge
        print(f"  Opti peer failed: {exc}", flush=True)
        raise SolverFailed("Opti peer", colds[-1], str(exc)) from None
    ours, ours_w = colds[-1].peak_accel_mps2, warms[-1].peak_accel_mps2
    peers = {"opti": peer}
    try:
        import rockit  # noqa: F401  (the bench extra)
    except ImportError:
        print("  rockit not installed (pip install -e '.[bench]'): not compared", flush=True)
    if with_rockit and "rockit" in sys.modules:
        try:
            peers["rockit"] = rockit_peer(problem, N, repeat=repeat)
        except RuntimeError as exc:
            print(f"  rockit peer failed: {exc}", flush=True)
    for name, result in peers.items():
        theirs, theirs_w = float(result["peak"]), float(result["warm_peak"])
        print(f"  powered phase alone: toolkit peak {ours:.6f} m/s^2, {name} peak {theirs:.6f} m/s^2, relative "
              f"difference {abs(ours - theirs) / abs(ours):.2e}; at +0.5 m/s {ours_w:.6f} against {theirs_w:.6f} "
              f"({abs(ours_w - theirs_w) / abs(ours_w):.2e})", flush=True)

    def med(values: list[float]) -> str:
        return f" (median {statistics.median(values):.3f})"

    cold_t = [r.stats.solve_time_s for r in colds]
    warm_t = [r.stats.solve_time_s for r in warms]
    rows = [
        _row("no braking: set-up", "toolkit", setup, "", None),
        _row(f"no braking: cold solve, min of {repeat}{med(cold_t)}", "toolkit", min(cold_t),
             str(colds[-1].stats.iterations), None),
        _row(f"no braking: warm re-solve +0.5 m/s, min of {repeat}{med(warm_t)}", "toolkit", min(warm_t),
             str(warms[-1].stats.iterations), None),
    ]
    for name, result in peers.items():
        cold_p, warm_p = list(result["cold"]), list(result["warm"])
        rows += [
            _row(f"no braking: set-up ({name}, RK4 x2 multiple shooting)", name, float(result["setup"]), "", None),
            _row("  first solve, building IPOPT's nlpsol", name, cold_p[0], "", None),
            _row(f"  cold solve, min of {repeat}{med(cold_p[1:])}", name, min(cold_p[1:]),
                 str(result["cold_iterations"]), None),
            _row("  first warm solve" + (", building the warm instance" if name == "opti" else ""), name,
                 warm_p[0] + float(result.get("warm_setup", 0.0)), "", None),
            _row(f"  warm re-solve +0.5 m/s, min of {repeat}{med(warm_p[1:])}", name, min(warm_p[1:]),
                 str(result["warm_iterations"]), None),
        ]
        cold_ratio, warm_ratio = min(cold_p[1:]) / min(cold_t), min(warm_p[1:]) / min(warm_t)
        print(f"  {name} / toolkit (min against min): cold {cold_ratio:.2f}x, warm {warm_ratio:.2f}x "
              "(target >= 5x)", flush=True)
        rows += [(f"  {name} time / toolkit time, cold (target >= 5)", name, f"{cold_ratio:.2f}", "", "5",
                  "yes" if cold_ratio >= 5 else "NO"),
                 (f"  {name} time / toolkit time, warm (target >= 5)", name, f"{warm_ratio:.2f}", "", "5",
                  "yes" if warm_ratio >= 5 else "NO")]
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-N", type=int, default=100, help="powered intervals (default 100)")
    parser.add_argument("--transcription", choices=[t.value for t in TranscriptionChoice],
                        default=TranscriptionChoice.MULTIPLE_SHOOTING.value)
    parser.add_argument("--previous", action="store_true",
                        help="also the previous default (Radau-3 collocation, N = 50, IPOPT), braking included")
    parser.add_argument("--degree", type=int, default=3, help="collocation degree (default 3)")
    parser.add_argument("--no-fatrop", action="store_true", help="skip fatrop")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sweep")
    parser.add_argument("--vm", action="store_true", help="also IPOPT on the virtual machine (compiled=False)")
    parser.add_argument("--growth", action="store_true", help="cold solves at N = 50, 100, 200, 400")
    parser.add_argument("--qp", action="store_true", help="HPIPM's iterations and time under three tolerance sets")
    parser.add_argument("--stages", action="store_true",
                        help="the instructions of each kind of stage's function, Jacobian and Hessian")
    parser.add_argument("--no-peer", action="store_true", help="skip the peers (CasADi Opti, rockit)")
    parser.add_argument("--no-rockit", action="store_true", help="skip the rockit peer (slow: ~10 s a solve)")
    parser.add_argument("--same-nlp", type=int, default=None, metavar="N",
                        help="also solve one NLP written twice (the toolkit's RK4 multiple shooting and the Opti "
                             "script with the same constraints) at N intervals and compare the optima")
    parser.add_argument("--sqp", type=int, default=None, metavar="N",
                        help="also the SQP (sqpmethod + HPIPM) against IPOPT on one multiple-shooting NLP at N "
                             "intervals, braking included")
    parser.add_argument("--sweep-command", action="store_true",
                        help="the README's sweep as a whole command in a fresh process (see the docstring)")
    parser.add_argument("--against", type=Path, default=None, metavar="DIR",
                        help="with --sweep-command: also the command of the checkout at DIR, in the same run")
    parser.add_argument("--repeat", type=int, default=5, help="cold and warm solves per solver (min, median)")
    args = parser.parse_args(argv)
    transcription = TranscriptionChoice(args.transcription).make(args.N, degree=args.degree)
    print(f"machine: {platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}; "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"default catapult and problem, {transcription.describe()}", flush=True)
    rows = [("step", "solver", "measured [s]", "iterations", "target [s]", "met")]
    code = 0
    default = make_solver(None, transcription).choice
    steps = [lambda: bench_solver(default, transcription, repeat=args.repeat)]
    if default is SolverChoice.SQP:
        steps.append(lambda: bench_update(transcription, args.repeat))
    if args.previous:
        steps.append(lambda: bench_solver(SolverChoice.IPOPT, DirectCollocation(N=50), repeat=args.repeat,
                                          tag=", Radau N = 50 (previous default)"))
    if args.vm:
        steps.append(lambda: bench_solver(SolverChoice.IPOPT, transcription, compiled=False, repeat=args.repeat))
    if args.qp:
        steps.append(lambda: bench_qp_tolerances(args.N, args.repeat))
    if args.stages:
        steps.append(lambda: bench_stages(args.N))
    if args.growth:
        choice = TranscriptionChoice(args.transcription)
        steps.append(lambda: bench_growth(lambda n: choice.make(n, degree=args.degree)))
    if not args.no_peer:
        steps.append(lambda: bench_peer(transcription, args.N, args.repeat, with_rockit=not args.no_rockit))
    if args.same_nlp is not None:
        steps.append(lambda: same_transcription(args.same_nlp))
    if args.sqp is not None:
        steps.append(lambda: bench_sqp(args.sqp, args.repeat, compiled=False if args.vm else None))
    if not args.no_sweep:
        steps.append(lambda: bench_sweep(transcription))
    if args.sweep_command:
        steps.append(lambda: bench_sweep_command(args.against, args.repeat))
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
