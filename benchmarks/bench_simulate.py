"""Speed of a default launch: ``catapult.simulate`` against ``scipy.integrate.solve_ivp`` on a NumPy model.

Run from the repository root::

    .venv/bin/python benchmarks/bench_simulate.py [--repeat 10] [--no-jit] [--no-baseline]

The variants of ``catapult.simulate``: the default (the segments' functions compiled into the
compiled-function cache, loaded from it), ``compiled=False`` (CasADi's virtual machine) and ``jit=True``
(CasADi's own jit, recompiled in every process). Each variant's set-up is reported (first launch of the
process: loading or compiling, rest state); the first build of the compiled segments is reported when the
cache did not hold them.

What is timed: the default launch of the paper (section 8, constant acceleration ``launch.acceleration_mps2``,
release at the end of the powered section) — the attached phase, then the cart alone braking until it stops
and the UAV in free flight for 2 s (about 3 s of simulated time) — once the functions are loaded and the
integrators built (both are set-up, reported separately). ``catapult.simulate.simulate_launch`` plus its
``summary``, default options (CVODES, rtol 1e-8, atol 1e-10, 1 ms output grid, events to 1e-9 s), best and
median of ``--repeat`` runs; and the same with ``SimulationOptions(jit=True)`` (the integrators compiled to
C with the system compiler; the compilation is set-up too).

The baseline is the same launch with ``scipy.integrate.solve_ivp`` (RK45, its default method, and DOP853,
its best explicit method at tight tolerances; the same rtol 1e-8 and atol 1e-10) on the model lambdified
with NumPy: ``sympy.lambdify(..., cse=True)`` of ``derivation.model.compose(...)`` for the pair, the cart
alone and the UAV (the SymPy derivation and lambdify are set-up, reported). It runs the same launch logic:
the thrust that holds the commanded along-track acceleration (the model is affine in the thrust: one
lambdified function returns ``xdot0`` and ``d xdot / dF``, and ``F = (a - a0) / b``),
the release by a terminal ``solve_ivp`` event at the end of the powered section, the UAV's initial state
from ``release_state``, the cart braked by ``launch.brake_force_N`` until a terminal stop event, and
rail-contact events on the four gaps in both cart phases.

A second baseline calls the compiled functions themselves from ``solve_ivp`` DOP853: the right-hand sides
and event functions of the same three segments (``SegmentModel.rhs`` and ``monitor``, compiled), through
``casadi.Function.buffer`` (no NumPy -> CasADi conversion), with the same terminal events.

A third comparison is no launch at all: the bare compiled CVODES integration of the same three segments
(``TimeScaledIntegrator.bare``: the same compiled right-hand side and options, from each segment's start
state over its duration, no events, no monitor, no Python between calls), once to the end of each segment
and once with the same 1 ms output grid. Issue 9 asks for the whole launch with its events within 2x of it.

Each variant is timed twice: with its summary (the separation clearance, the peaks) and the launch alone,
which is what the baselines do and what the targets compare.

Targets (issue 9): at most 5 ms per launch after loading; within 2x of the bare integration of its
segments; at least 3x faster than ``solve_ivp`` DOP853 calling the compiled functions; at least 30x faster
than ``solve_ivp`` RK45 on NumPy ``lambdify(cse=True)``; release speeds agreeing to 1e-6 relative. A script,
not a test: it prints tables and exits 0 (1 when the release speeds disagree).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


from _common import best_of as timed  # noqa: E402
from _common import table  # noqa: E402

from catapult.model.parameters import P_NAMES, CatapultConfig, model_vector  # noqa: E402
from catapult.simulate import SimulationOptions, initial_state, simulate_launch  # noqa: E402
from catapult.simulate.events import EventKind  # noqa: E402

RTOL, ATOL = 1e-8, 1e-10
UAV_FLIGHT_S = 2.0




# ---------------------------------------------------------------------------------------- catapult.simulate
def launch_with(options: SimulationOptions) -> dict:
    result = simulate_launch(options=options)
    return result.summary


def launch_alone(options: SimulationOptions) -> dict:
    """The launch without its summary (what the baselines do: they compute no separation clearance)."""
    result = simulate_launch(options=options)
    return {"release_speed_mps": result.release.speed_mps}


# ------------------------------------------------------------------ bare compiled CVODES, same segments
class BareSegments:
    """The segments of a launch integrated by their plain compiled integrators, one call each (no events,
    no monitor): ``grid=False`` to each segment's end, ``grid=True`` with the launch's output steps."""

    def __init__(self, result, dt: float) -> None:
        self.calls = []
        for series in (result.attached, result.cart, result.uav):
            for run in series.runs:
                duration = float(run.t[-1] - run.t[0])
                steps = max(1, round(duration / dt))
                p = np.concatenate([[run.t[0], duration], run.launch_vector])
                self.calls.append((run.model.integrator, steps, np.array(run.x[0]), p, np.array(run.x[-1])))
        self.functions = {grid: [integrator.bare(steps if grid else 1) for integrator, steps, *_ in self.calls]
                          for grid in (False, True)}

    def run(self, grid: bool) -> float:
        """Integrate every segment; returns the largest relative difference of the end states from the launch's."""
        worst = 0.0
        for fun, (_, _, x0, p, x_end) in zip(self.functions[grid], self.calls, strict=True):
            xf = np.array(fun(x0=x0, p=p)["xf"])[:, -1]
            worst = max(worst, float(np.max(np.abs(xf - x_end) / (1.0 + np.abs(x_end)))))
        return worst


# ------------------------------------------------------------------------ compiled functions + solve_ivp
class BufferedCall:
    """``fun(t, x, q) -> column`` called through its buffer: NumPy in and out without conversion."""

    def __init__(self, fun) -> None:
        self._buffer, self._eval = fun.buffer()
        self._t, self._x, self._q = np.zeros(1), np.zeros(12), np.zeros(fun.nnz_in(2))
        self.out = np.zeros(fun.nnz_out(0))
        for i, arr in enumerate((self._t, self._x, self._q)):
            self._buffer.set_arg(i, memoryview(arr))
        self._buffer.set_res(0, memoryview(self.out))

    def __call__(self, t: float, x: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
        self._t[0] = t
        self._x[:] = x
        if q is not None:
            self._q[:] = q
        self._eval()
        return self.out


class CompiledScipyLaunch:
    """The default launch with ``solve_ivp`` on the compiled segment functions of ``catapult.simulate``."""

    def __init__(self, result) -> None:
        from catapult.runtime.functions import load

        self.q = result.attached.runs[0].launch_vector
        self.models = {"pair": result.attached.runs[0].model, "cart": result.cart.runs[0].model,
                       "uav": result.uav.runs[0].model}
        self.rhs = {k: BufferedCall(m.rhs) for k, m in self.models.items()}
        self.monitor = {k: BufferedCall(m.monitor) for k, m in self.models.items()}
        for call in (*self.rhs.values(), *self.monitor.values()):
            call(0.0, np.zeros(12), self.q)  # the launch vector stays in the buffers
        self.release_state = load("release_state")
        self.p = self.q[: len(P_NAMES)]
        self.compiled = all(m.rhs.class_name() == "External" for m in self.models.values())

    def _events(self, key: str) -> list[Callable]:
        model, monitor = self.models[key], self.monitor[key]
        events = []
        for i, spec in enumerate(model.events):
            def g(t: float, x: np.ndarray, i: int = i) -> float:
                return float(monitor(t, x)[i])
            g.terminal, g.direction = True, int(spec.direction)  # type: ignore[attr-defined]
            events.append(g)
        return events

    def run(self, x0: np.ndarray, method: str = "DOP853") -> dict:
        from scipy.integrate import solve_ivp

        rhs = self.rhs
        attached = solve_ivp(lambda t, x: rhs["pair"](t, x).copy(), (0.0, 30.0), x0, method=method, rtol=RTOL,
                             atol=ATOL, events=self._events("pair"))
        hit = [i for i, te in enumerate(attached.t_events) if te.size]
        if attached.status != 1 or [self.models["pair"].events[i].kind for i in hit] != [EventKind.RELEASE]:
            raise RuntimeError(f"compiled baseline: no release ({hit})")
        t_rel, x_rel = float(attached.t_events[hit[0]][0]), attached.y_events[hit[0]][0]
        cart = solve_ivp(lambda t, x: rhs["cart"](t, x).copy(), (t_rel, t_rel + 30.0), x_rel, method=method,
                         rtol=RTOL, atol=ATOL, events=self._events("cart"))
        x_uav = np.array(self.release_state(x_rel, self.p), dtype=float).ravel()
        flight = solve_ivp(lambda t, x: rhs["uav"](t, x).copy(), (t_rel, t_rel + UAV_FLIGHT_S), x_uav,
                           method=method, rtol=RTOL, atol=ATOL, events=self._events("uav"))
        pair_out = self.models["pair"].channel_table(np.array([t_rel]), x_rel[None, :], self.q)[0]
        v_index = self.models["pair"].channel_names.index("v_track_mps")
        stop = [te.size for te in cart.t_events]
        return {"release_time_s": t_rel, "release_speed_mps": float(pair_out[v_index]),
                "nfev": attached.nfev + cart.nfev + flight.nfev, "cart_events": stop}


# ------------------------------------------------------------------------------------- NumPy + solve_ivp
class NumpyLaunch:
    """The default launch on lambdified SymPy expressions, integrated with ``solve_ivp``."""

    def __init__(self) -> None:
        import sympy as sp

        from derivation import model
        from derivation.loads import param
        from derivation.symbols import STATE

        t0 = time.perf_counter()
        pair, cart, uav = model.cart_model(), model.cart_alone_model(), model.uav_model()
        exprs = {"pair": model.compose(pair), "cart": model.compose(cart), "uav": model.compose(uav)}
        f_motor, t_uav = model.F_MOTOR, model.T_UAV
        # Affine in the thrust: xdot = xdot0 + F xdot_f, both from one lambdified function (shared CSE).
        pair_split = [*exprs["pair"].subs(f_motor, 0), *exprs["pair"].diff(f_motor).subs(f_motor, 0)]
        release = model.release_state()
        self.t_derive = time.perf_counter() - t0
        t0 = time.perf_counter()
        x, p = list(STATE), [param(name) for name in P_NAMES]
        self.f_pair = sp.lambdify([x, [t_uav], p], pair_split, "numpy", cse=True)
        self.f_cart = sp.lambdify([x, [f_motor], p], list(exprs["cart"]), "numpy", cse=True)
        # the UAV flies with its pitch hold in the loop, as in catapult.simulate (delta_e a function of x)
        uav_closed = exprs["uav"].xreplace({model.DELTA_E: model.pitch_hold()})
        self.f_uav = sp.lambdify([x, [t_uav], p], list(uav_closed), "numpy", cse=True)
        speed = pair.outputs["track"][1]
        self.track = sp.lambdify([x, p], list(pair.outputs["track"][0:2]), "numpy", cse=True)
        self.speed_grad = sp.lambdify([x, p], list(sp.Matrix([speed]).jacobian(STATE)), "numpy", cse=True)
        self.gaps = sp.lambdify([x, p], list(pair.outputs["gaps"]), "numpy", cse=True)
        self.release = sp.lambdify([x, p], list(release), "numpy", cse=True)
        self.t_lambdify = time.perf_counter() - t0

    def run(self, config: CatapultConfig, x0: np.ndarray, method: str) -> dict:
        from scipy.integrate import solve_ivp

        p = model_vector(config)
        a_cmd, limit = config.launch.acceleration_mps2, config.motor.max_force_N
        thrust_uav, brake = config.launch.uav_thrust_N, config.launch.brake_force_N
        powered = config.track.powered_length_m
        end = powered + config.track.braking_length_m

        def pair_rhs(_t: float, x: np.ndarray) -> np.ndarray:
            split = np.array(self.f_pair(x, [thrust_uav], p))
            f0, f1 = split[:12], split[12:]
            grad = np.array(self.speed_grad(x, p))
            force = min(max((a_cmd - grad @ f0) / (grad @ f1), -limit), limit)
            return f0 + force * f1

        def cart_rhs(_t: float, x: np.ndarray) -> np.ndarray:
            return np.array(self.f_cart(x, [-brake], p))

        def uav_rhs(_t: float, x: np.ndarray) -> np.ndarray:
            return np.array(self.f_uav(x, [thrust_uav], p))

        def terminal(fun: Callable[[float, np.ndarray], float], direction: int) -> Callable:
            fun.terminal, fun.direction = True, direction  # type: ignore[attr-defined]
            return fun

        contacts = [terminal(lambda _t, x, i=i: self.gaps(x, p)[i], -1) for i in range(4)]
        released = terminal(lambda _t, x: self.track(x, p)[0] - powered, 1)
        attached = solve_ivp(pair_rhs, (0.0, 30.0), x0, method=method, rtol=RTOL, atol=ATOL,
                             events=[released, *contacts])
        if attached.status != 1 or attached.t_events[0].size == 0:
            raise RuntimeError(f"baseline: no release ({attached.message})")
        t_rel, x_rel = float(attached.t_events[0][0]), attached.y_events[0][0]
        stopped = terminal(lambda _t, x: self.track(x, p)[1], -1)
        overrun = terminal(lambda _t, x: self.track(x, p)[0] - end, 1)
        cart = solve_ivp(cart_rhs, (t_rel, t_rel + 30.0), x_rel, method=method, rtol=RTOL, atol=ATOL,
                         events=[stopped, overrun, *contacts])
        x_uav = np.array(self.release(x_rel, p), dtype=float)
        flight = solve_ivp(uav_rhs, (t_rel, t_rel + UAV_FLIGHT_S), x_uav, method=method, rtol=RTOL, atol=ATOL)
        stop = cart.y_events[0][0] if cart.t_events[0].size else None
        return {
            "release_time_s": t_rel,
            "release_speed_mps": float(self.track(x_rel, p)[1]),
            "cart_stop_position_m": None if stop is None else float(self.track(stop, p)[0]),
            "uav_height_after_flight_m": float(-flight.y[2, -1]),
            "nfev": attached.nfev + cart.nfev + flight.nfev,
        }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10, help="runs of catapult.simulate per variant")
    parser.add_argument("--baseline-repeat", type=int, default=2, help="runs of the solve_ivp baseline")
    parser.add_argument("--no-jit", action="store_true", help="skip the jit=True variant")
    parser.add_argument("--no-baseline", action="store_true", help="skip the solve_ivp baseline")
    parser.add_argument("--methods", nargs="+", default=["RK45", "DOP853"],
                        help="solve_ivp methods of the baseline (RK45 is solve_ivp's default)")
    args = parser.parse_args(argv)

    print(f"machine: {platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f} (1 min)")
    config = CatapultConfig()
    variants = {"catapult.simulate (cvodes, compiled)": SimulationOptions(uav_flight_time_s=UAV_FLIGHT_S),
                "catapult.simulate (cvodes, compiled=False)": SimulationOptions(uav_flight_time_s=UAV_FLIGHT_S,
                                                                                compiled=False)}
    if not args.no_jit:
        variants["catapult.simulate (cvodes, jit=True)"] = SimulationOptions(uav_flight_time_s=UAV_FLIGHT_S, jit=True)

    rows = [("run", "set-up [s]", "best [ms]", "median [ms]", "release speed [m/s]")]
    results: dict[str, tuple[list[float], dict]] = {}
    alone: dict[str, list[float]] = {}
    for name, options in variants.items():
        t0 = time.perf_counter()
        summary = launch_with(options)  # builds (and for jit compiles) the integrators, computes the rest state
        setup = time.perf_counter() - t0
        if summary["outcome"] != "stopped" or not summary["released"]:
            print(f"{name}: the default launch did not end with a release and a stop: {summary['outcome']}")
        times, summary = timed(lambda options=options: launch_with(options), args.repeat)
        results[name] = (times, summary)
        rows.append((f"{name} + summary", f"{setup:.2f}", f"{1e3 * min(times):.1f}",
                     f"{1e3 * statistics.median(times):.1f}", f"{summary['release_speed_mps']:.9f}"))
        alone[name], _ = timed(lambda options=options: launch_alone(options), args.repeat)
        rows.append((f"{name}, launch alone", "", f"{1e3 * min(alone[name]):.1f}",
                     f"{1e3 * statistics.median(alone[name]):.1f}", ""))
    code = 0
    default = next(iter(variants))
    bare = BareSegments(simulate_launch(options=variants[default]), variants[default].output_step_s)
    bare_best = {}
    for grid in (False, True):
        bare.run(grid)  # first call of each integrator (CVODES memory)
        times, worst = timed(lambda grid=grid: bare.run(grid), args.repeat)
        bare_best[grid] = min(times)
        rows.append((f"bare compiled CVODES, the {len(bare.calls)} segments in one call each"
                     f"{', 1 ms output grid' if grid else ', end only'} (end states {worst:.0e} from the launch's)",
                     "", f"{1e3 * min(times):.2f}", f"{1e3 * statistics.median(times):.2f}", ""))
    baselines: dict[str, tuple[list[float], dict]] = {}
    if not args.no_baseline:
        fast = CompiledScipyLaunch(simulate_launch(options=variants[next(iter(variants))]))
        x0 = initial_state(config)
        times, base = timed(lambda: fast.run(x0, "DOP853"), max(args.baseline_repeat, 5))
        baselines["DOP853 on the compiled functions"] = (times, base)
        rows.append((f"solve_ivp DOP853 on the compiled segment functions (nfev {base['nfev']})", "",
                     f"{1e3 * min(times):.1f}", f"{1e3 * statistics.median(times):.1f}",
                     f"{base['release_speed_mps']:.9f}"))
        numpy_launch = NumpyLaunch()
        x0 = initial_state(config)
        for method in args.methods:
            times, base = timed(lambda method=method: numpy_launch.run(config, x0, method), args.baseline_repeat)
            baselines[f"{method} on lambdify"] = (times, base)
            rows.append((f"solve_ivp {method} on lambdify (nfev {base['nfev']})",
                         f"{numpy_launch.t_derive:.1f} + {numpy_launch.t_lambdify:.1f}",
                         f"{1e3 * min(times):.0f}", f"{1e3 * statistics.median(times):.0f}",
                         f"{base['release_speed_mps']:.9f}"))
    print()
    print(table(rows))
    print()
    checks = [("check", "value", "target", "met")]
    targets = {"DOP853 on the compiled functions": 3.0, "RK45 on lambdify": 30.0}
    for name, (times, summary) in results.items():
        best = min(alone[name])
        checks.append((f"{name}: best time, launch alone", f"{1e3 * best:.1f} ms", "<= 5 ms",
                       "yes" if best <= 0.005 else "no"))
        checks.append((f"{name}: best time with the summary", f"{1e3 * min(times):.1f} ms", "", ""))
        if name == default:
            for grid, label in ((False, "end only"), (True, "with the output grid")):
                ratio = best / bare_best[grid]
                checks.append((f"{name}: launch / bare CVODES ({label})", f"{ratio:.2f}x",
                               "<= 2x" if not grid else "", ("yes" if ratio <= 2.0 else "no") if not grid else ""))
        for method, (base_times, base) in baselines.items():
            ratio = min(base_times) / best  # the baselines compute no summary
            target = targets.get(method)
            checks.append((f"{name}: solve_ivp {method} / this", f"{ratio:.1f}x",
                           f">= {target:g}x" if target else "", ("yes" if ratio >= target else "no") if target else ""))
            diff = abs(summary["release_speed_mps"] / base["release_speed_mps"] - 1.0)
            checks.append((f"{name}: release speed vs {method}", f"{diff:.1e} relative", "<= 1e-6",
                           "yes" if diff <= 1e-6 else "no"))
            if diff > 1e-6:
                code = 1
    for method, (_, base) in baselines.items():
        if "cart_stop_position_m" not in base:
            continue
        stop = results[next(iter(results))][1]["cart_stop_position_m"]
        checks.append((f"cart stop position, simulate / {method}",
                       f"{stop:.6f} / {base['cart_stop_position_m']:.6f} m", "", ""))
    print(table(checks))
    print(f"\nload average after the runs: {os.getloadavg()[0]:.2f} (1 min)")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
