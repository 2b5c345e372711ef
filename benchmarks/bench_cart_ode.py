"""Speed of ``cart_ode``: the generated C in a C loop, and CasADi against NumPy ``lambdify`` on 100,000 states.

Run from the repository root::

    .venv/bin/python benchmarks/bench_cart_ode.py [--evaluations 1000000] [--states 100000] [--repeat 3]

1. ``benchmarks/cart_ode_loop.c`` is compiled with ``-O2`` against a temporary copy of ``generated/c`` and
   calls ``cart_ode`` on varying states; reported: ns per evaluation (min and median of the repeats).
   Target: at most 1 us.
2. ``cart_ode`` from ``generated/cart_ode.casadi`` evaluated at N random states with ``f.map(N, "serial")``
   (and ``"openmp"`` and ``"thread"`` where CasADi supports them), against ``sympy.lambdify(..., cse=True)``
   of ``derivation.model.compose(derivation.model.cart_model())`` vectorised over the same states. Reported:
   times, the ratio (target: CasADi at least 10x faster), the largest relative difference (target 1e-12,
   relative to each state derivative's largest magnitude over the sample), and the lambdify build time.
   The CasADi rows are the serialised SX Function (CasADi's virtual machine) and, for comparison, the same
   function compiled from ``generated/c`` into a shared object and loaded with ``casadi.external``.
3. ``catapult.runtime.functions.evaluate_batch("cart_ode", states, inputs, p)``: the compiled model library (loaded
   from the compiled-function cache), states as rows of NumPy arrays handed over without conversion
   (``Function.buffer``), ``map`` on one thread per core, ``p`` shared. Against the same lambdify on the same
   100,000 states; target at least 2x on 2 cores, values equal to 1e-12 (relative, as above). The same with
   ``cart_ode_uniform`` (``cart_ode`` without the rails' ripple terms, for a uniform rail), its ratio against
   ``cart_ode``'s batch and its difference from it (0 at the default, uniform, parameters).
4. The compiled model library in a fresh process: the first build (an empty cache folder: compile the
   shipped ``generated/c/catapult_model.c``) and loading it from the cache (``functions.load("cart_ode")``
   with the cache warm; target at most 50 ms), min and median of ``--repeat`` processes each.

A script, not a test: it prints tables and exits 0 (1 when a step fails to run).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import casadi as ca  # noqa: E402
from _common import best_of, table  # noqa: E402

from catapult.model.parameters import P_NAMES, CatapultConfig, model_vector  # noqa: E402
from catapult.runtime.functions import load  # noqa: E402

HARNESS = ROOT / "benchmarks" / "cart_ode_loop.c"
C_DIR = ROOT / "generated" / "c"
CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Wmissing-prototypes", "-Werror", "-pedantic")




# ------------------------------------------------------------------------------------------- 1. C loop
def bench_c_loop(evaluations: int, repeat: int) -> list[float]:
    """ns per evaluation of each run of the compiled harness."""
    with tempfile.TemporaryDirectory(prefix="bench-cart-ode-") as tmp:
        c_copy = Path(tmp) / "c"
        shutil.copytree(C_DIR, c_copy)
        exe = Path(tmp) / "cart_ode_loop"
        subprocess.run(["gcc", *CFLAGS, "-I", str(c_copy), str(HARNESS), str(c_copy / "catapult_model.c"),
                        "-lm", "-o", str(exe)], check=True, capture_output=True, text=True)
        results = []
        for _ in range(repeat):
            out = subprocess.run([str(exe), str(evaluations)], check=True, capture_output=True, text=True).stdout
            fields = dict(item.split("=") for item in out.split())
            results.append(float(fields["ns_per_eval"]))
        return results


# ---------------------------------------------------------------------------- 2. CasADi vs lambdify
def random_states(n: int, rng: np.random.Generator) -> np.ndarray:
    """n plausible states (12, n) of the levitating cart on a level base: gaps 4-16 mm, 0-25 m/s."""
    low = np.array([0, -0.005, -0.043, -0.02, -0.02, -0.05, 0, -0.5, -0.5, -1, -1, -1])
    high = np.array([10, 0.005, -0.037, 0.02, 0.02, 0.05, 25, 0.5, 0.5, 1, 1, 1])
    return rng.uniform(low, high, (n, 12)).T


def openmp_available() -> bool:
    """Whether this CasADi build evaluates ``map(..., "openmp")`` in parallel (it warns and falls back if not)."""
    probe = ("import casadi as ca\nx = ca.SX.sym('x')\n"
             "ca.Function('f', [x], [x]).map(2, 'openmp')\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=False)
    return out.returncode == 0 and "WITH_OPENMP" not in out.stdout + out.stderr


def bench_map_vs_lambdify(n: int, repeat: int) -> None:
    import sympy as sp

    from derivation import model
    from derivation.codegen_c import build_shared_library, load_external
    from derivation.loads import param
    from derivation.symbols import STATE

    rng = np.random.default_rng(20261213)
    xs = random_states(n, rng)
    us = np.vstack([rng.uniform(0, 400, n), rng.uniform(0, 12, n)])
    p = model_vector(CatapultConfig())
    f = load("cart_ode", compiled=False)

    t0 = time.perf_counter()
    expr = model.compose(model.cart_model())
    t_compose = time.perf_counter() - t0
    t0 = time.perf_counter()
    reference = sp.lambdify([list(STATE), [model.F_MOTOR, model.T_UAV], [param(name) for name in P_NAMES]],
                            list(expr), modules="numpy", cse=True)
    t_lambdify = time.perf_counter() - t0

    def numpy_eval() -> np.ndarray:
        return np.array([np.broadcast_to(v, (n,)) for v in reference(list(xs), list(us), list(p))])

    times_np, expected = best_of(numpy_eval, repeat)
    # CasADi's own input type, converted once outside the timings (reported separately below).
    t0 = time.perf_counter()
    dm_args = [ca.DM(np.asfortranarray(a)) for a in (xs, us, np.tile(p[:, None], (1, n)))]
    t_to_dm = time.perf_counter() - t0
    modes = ["serial", "thread"] + (["openmp"] if openmp_available() else [])
    rows = [("evaluator", f"time for {n} states [ms]", "per state [ns]", "lambdify / this", "max rel diff")]
    scale = np.max(np.abs(expected), axis=1, keepdims=True)
    rows.append(("numpy lambdify(cse=True)", f"{1e3 * min(times_np):.1f}", f"{1e9 * min(times_np) / n:.0f}",
                 "1.0", "reference"))
    with tempfile.TemporaryDirectory(prefix="bench-cart-ode-so-") as tmp:
        # The same function compiled: generated/c as a shared object, loaded with casadi.external.
        c_copy = Path(tmp) / "c"
        shutil.copytree(C_DIR, c_copy)
        compiled = load_external("cart_ode", build_shared_library(c_copy, Path(tmp) / "so"))
        for kind, function in (("SX virtual machine", f), ("generated C (.so)", compiled)):
            for mode in modes:
                mapped = function.map(n, mode, os.cpu_count() or 1) if mode == "thread" else function.map(n, mode)
                times, got = best_of(lambda mapped=mapped: mapped(*dm_args), repeat)
                rel = np.max(np.abs(np.array(got) - expected) / np.maximum(np.abs(expected), scale))
                label = f"casadi {kind}, map {mode}" + (f" x{os.cpu_count()}" if mode == "thread" else "")
                rows.append((label, f"{1e3 * min(times):.1f}", f"{1e9 * min(times) / n:.0f}",
                             f"{min(times_np) / min(times):.2f}", f"{rel:.2e}"))
    print(table(rows))
    if "openmp" not in modes:
        print('casadi map "openmp": not available (this CasADi was not compiled with WITH_OPENMP=ON; it falls '
              'back to serial)')
    print(f"SymPy compose: {t_compose:.2f} s; lambdify(cse=True) build: {t_lambdify:.2f} s; numpy -> casadi.DM "
          f"conversion of the inputs: {1e3 * t_to_dm:.0f} ms (none of these is in the times above)")
    print("max rel diff: |casadi - numpy| / max(|numpy|, largest |numpy| of that state derivative); target 1e-12")


def bench_batch(n: int, repeat: int) -> None:
    import sympy as sp

    from catapult.runtime.functions import evaluate_batch
    from derivation import model
    from derivation.loads import param
    from derivation.symbols import STATE

    rng = np.random.default_rng(20261215)
    xs = random_states(n, rng)
    us = np.vstack([rng.uniform(0, 400, n), rng.uniform(0, 12, n)])
    p = model_vector(CatapultConfig())
    reference = sp.lambdify([list(STATE), [model.F_MOTOR, model.T_UAV], [param(name) for name in P_NAMES]],
                            list(model.compose(model.cart_model())), modules="numpy", cse=True)

    def numpy_eval() -> np.ndarray:
        return np.array([np.broadcast_to(v, (n,)) for v in reference(list(xs), list(us), list(p))])

    times_np, expected = best_of(numpy_eval, repeat)
    states, inputs = np.ascontiguousarray(xs.T), np.ascontiguousarray(us.T)  # one row per state
    t0 = time.perf_counter()
    evaluate_batch("cart_ode", states, inputs, p)  # builds the mapped Function and its buffers (set-up)
    t_setup = time.perf_counter() - t0
    times, (got,) = best_of(lambda: evaluate_batch("cart_ode", states, inputs, p), repeat)
    evaluate_batch("cart_ode_uniform", states, inputs, p)
    times_u, (got_u,) = best_of(lambda: evaluate_batch("cart_ode_uniform", states, inputs, p), repeat)
    scale = np.max(np.abs(expected), axis=1, keepdims=True)
    rel = np.max(np.abs(got.T - expected) / np.maximum(np.abs(expected), scale))
    rel_u = np.max(np.abs(got_u.T - expected) / np.maximum(np.abs(expected), scale))
    ratio = min(times_np) / min(times)
    print(table([
        ("evaluator", "min [ms]", "median [ms]", "lambdify / this (min)", "max rel diff", "target"),
        ("numpy lambdify(cse=True)", f"{1e3 * min(times_np):.1f}", f"{1e3 * statistics.median(times_np):.1f}",
         "1.0", "reference", ""),
        (f"functions.evaluate_batch, compiled, {os.cpu_count()} threads", f"{1e3 * min(times):.1f}",
         f"{1e3 * statistics.median(times):.1f}", f"{ratio:.2f}", f"{rel:.2e}",
         f">= 2x: {'met' if ratio >= 2 else 'NOT met'}; 1e-12: {'met' if rel <= 1e-12 else 'NOT met'}"),
        ("functions.evaluate_batch of cart_ode_uniform", f"{1e3 * min(times_u):.1f}",
         f"{1e3 * statistics.median(times_u):.1f}", f"{min(times_np) / min(times_u):.2f}", f"{rel_u:.2e}",
         f"{min(times) / min(times_u):.2f}x cart_ode's batch"),
    ]))
    print(f"set-up of the batch (mapped Function and buffers, once per size): {1e3 * t_setup:.0f} ms")


_LOAD = """
import time
t0 = time.perf_counter()
from catapult.runtime import functions
f = functions.load("cart_ode")
print(time.perf_counter() - t0, f.class_name())
"""
# What a script that builds its parameter vector has imported already; then load() is the library alone.
_LOAD_AFTER_PARAMETERS = """
import time
from catapult.runtime import functions
from catapult.model import parameters
t0 = time.perf_counter()
f = functions.load("cart_ode")
print(time.perf_counter() - t0, f.class_name())
"""


def bench_library_build(repeat: int) -> None:
    """First build (empty cache) and load from the cache, each in a fresh process."""
    rows = [("fresh process", "min [s]", "median [s]", "evaluator", "target")]
    with tempfile.TemporaryDirectory(prefix="bench-cache-") as tmp:
        env = {**os.environ, "CATAPULT_CACHE_DIR": tmp}
        env.pop("CATAPULT_COMPILE", None)
        import_only = "import time\nt0 = time.perf_counter()\nfrom catapult.runtime import functions\n" \
                      "print(time.perf_counter() - t0, 'import')\n"
        for label, script, clear, target in (
                ("import catapult.runtime.functions (no load)", import_only, False, ""),
                ("first build: import + compile + load", _LOAD, True, "report"),
                ("cache warm: import + load", _LOAD, False, ""),
                ("cache warm: load after importing catapult.model.parameters", _LOAD_AFTER_PARAMETERS, False,
                 "<= 0.050")):
            times, kind = [], ""
            for _ in range(repeat):
                if clear:
                    shutil.rmtree(tmp)
                    os.mkdir(tmp)
                out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True,
                                     check=True, cwd=ROOT).stdout.split()
                times.append(float(out[0]))
                kind = out[1]
            rows.append((label, f"{min(times):.3f}", f"{statistics.median(times):.3f}", kind, target))
        rows.append(("load (cache warm minus import; includes importing catapult.model.parameters)",
                     f"{float(rows[3][1]) - float(rows[1][1]):.3f}", f"{float(rows[3][2]) - float(rows[1][2]):.3f}",
                     "External", ""))
    print(table(rows))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--evaluations", type=int, default=1_000_000, help="C loop length (default 1e6)")
    parser.add_argument("--states", type=int, default=100_000, help="states for the vectorised comparison")
    parser.add_argument("--repeat", type=int, default=5, help="repetitions of each timing (min and median)")
    args = parser.parse_args(argv)
    load1, load5, _ = os.getloadavg()
    print(f"cart_ode benchmark, casadi {ca.__version__}, numpy {np.__version__}, {os.cpu_count()} cores, "
          f"load average {load1:.1f} (1 min) {load5:.1f} (5 min) at the start")
    print()
    print(f"1. generated C, {args.evaluations} calls in a C loop (-O2), {args.repeat} runs")
    ns = bench_c_loop(args.evaluations, args.repeat)
    print(table([("ns per evaluation", "min", "median", "target"),
                 ("cart_ode (C)", f"{min(ns):.0f}", f"{statistics.median(ns):.0f}", "<= 1000")]))
    print()
    print(f"2. cart_ode at {args.states} states, best of {args.repeat}")
    bench_map_vs_lambdify(args.states, args.repeat)
    print()
    print(f"3. functions.evaluate_batch at {args.states} states, {args.repeat} runs")
    bench_batch(args.states, args.repeat)
    print()
    print(f"4. the compiled model library, {args.repeat} fresh processes each")
    bench_library_build(args.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
