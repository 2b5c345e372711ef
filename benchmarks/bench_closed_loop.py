"""The closed loop against the open loop: the Monte Carlo study of the launch controller, and its cost.

Run from the repository root::

    .venv/bin/python benchmarks/bench_closed_loop.py [--samples 1000] [--workers 2] [--out out/closed_loop]
        [--controllers none lqr mpc]

The study ``catapult/data/closed_loop_study.toml`` (UAV mass +-10 %, cart drag area +-30 %, levitation
reference force sd 10 %, motor force factor sd 3 %, UAV thrust sd 10 %), plain random design, seed 1, flown
on the same samples by each of ``--controllers``: ``none`` (the nominal launch's thrust table, open loop),
``lqr`` (the position-scheduled LQR about it, encoder noise seeded per sample) and ``mpc`` (the shrinking-horizon
MPC on the same reference; ``benchmarks/bench_mpc.py`` times its step). It prints, for each, the 99 % quantile of the
release-speed error's magnitude with its distribution-free 95 % interval, the share within 0.05 m/s (Wilson
interval), the rail contacts and failures, the wall time and launches per second; and writes the figure
``release_speed_error`` (PNG, SVG) with both distributions into ``--out``.

Then the cost of one launch in one process (best of ``--repeat``): the default launch open loop on its
thrust table against the same launch under the LQR (the peer in the same run: the ratio), and the LQR's
computation per sample (median and worst of ``command``, noise and limits included) against the sample period.
With ``gcc`` on the path, the same law as C (:func:`catapult.control.codegen.write_lqr_c`, ``-O2``) is timed
too: ``catapult_lqr_command`` over the reference's own measurements, repeated, per call. A script, not a test:
exit 0.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import best_of, table  # noqa: E402

from catapult.control import LqrController, Reference  # noqa: E402
from catapult.control.codegen import write_lqr_c  # noqa: E402
from catapult.simulate import simulate_launch  # noqa: E402
from catapult.simulate.plots import save_figure  # noqa: E402
from catapult.studies import load_study, run_study  # noqa: E402
from catapult.studies.controlled import _thrust_table  # noqa: E402
from catapult.studies.plots import release_error_figure  # noqa: E402
from catapult.studies.statistics import RELEASE_SPEED_TOLERANCE_MPS  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path("out/closed_loop"))
    parser.add_argument("--controllers", nargs="+", choices=("none", "lqr", "mpc"), default=["none", "lqr", "mpc"])
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    study = load_study(ROOT / "catapult" / "data" / "closed_loop_study.toml")
    rows, errors = [("controller", "99 % |error| [m/s]", "95 % interval", "within 0.05 m/s", "rail contacts",
                     "failures", "wall [s]", "launches/s", "worst sample [ms]", "deadline misses",
                     "solver failures")], {}
    summary = {}
    with tempfile.TemporaryDirectory() as tmp:
        for choice in args.controllers:
            t0 = time.perf_counter()
            result = run_study(study, args.samples, 1, Path(tmp) / choice, workers=args.workers, controller=choice,
                               progress=None, figures=False)
            wall = time.perf_counter() - t0
            e = result.statistics["release_speed_error"]
            lo, hi = e["abs_quantile_0.99_ci95_mps"]
            contacts = sum(r["outcome"] == "rail_contact" for r in result.rows)
            failures = result.statistics["failure"]["any"]["count"]
            w_lo, w_hi = e["within_tolerance_wilson_ci95"]
            high = "inf" if hi is None else f"{hi:.4f}"
            rows.append((choice, f"{e['abs_quantile_0.99_mps']:.4f}", f"[{lo:.4f}, {high}]",
                         f"{e['within_tolerance']}/{args.samples} [{w_lo:.3f}, {w_hi:.3f}]", str(contacts),
                         str(failures), f"{wall:.1f}", f"{args.samples / wall:.1f}",
                         *(("-", "-", "-") if (cost := e["controller"]) is None else
                           (f"{cost['max_compute_s'] * 1e3:.1f}", str(cost["deadline_misses"]),
                            str(cost["failures"])))))
            errors[choice] = np.array([np.nan if r["release_speed_error_mps"] is None else r["release_speed_error_mps"]
                                       for r in result.rows])
            summary[choice] = {"release_speed_error": e, "rail_contacts": contacts, "failures": failures,
                               "wall_s": wall, "engine": result.engine}
    print(table(rows))
    labels = {"none": "open loop (none)", "lqr": "LQR", "mpc": "MPC"}
    written = save_figure(release_error_figure({labels[c]: errors[c] for c in args.controllers},
                                               RELEASE_SPEED_TOLERANCE_MPS), args.out / "release_speed_error")
    (args.out / "closed_loop.json").write_text(json.dumps(summary, indent=1) + "\n")
    print("wrote", ", ".join(str(p) for p in written), "and", args.out / "closed_loop.json")

    config = study.config
    reference = Reference.of_launch(config)
    table_profile = _thrust_table(reference, None)
    controller = LqrController.for_launch(config)
    simulate_launch(config, table_profile)  # warm-up: every segment built and loaded
    simulate_launch(config, controller=controller)
    open_times, _ = best_of(lambda: simulate_launch(config, table_profile).summary, args.repeat)
    closed_times, closed = best_of(lambda: simulate_launch(config, controller=controller), args.repeat)
    compute = closed.control.compute_s
    print(table([
        ("launch (default, with its summary)", "best [ms]", "median [ms]", "ratio to open loop (best)"),
        ("open loop, thrust table (cvodes)", f"{min(open_times) * 1e3:.1f}", f"{np.median(open_times) * 1e3:.1f}", "1"),
        ("LQR in the loop (held-step RK4)", f"{min(closed_times) * 1e3:.1f}", f"{np.median(closed_times) * 1e3:.1f}",
         f"{min(closed_times) / min(open_times):.2f}"),
    ]))
    print(table([
        ("LQR command per sample", "median [us]", "99.9 % [us]", "worst [us]", "samples", "period [us]"),
        ("noise + compiled law + limits", f"{np.median(compute) * 1e6:.1f}", f"{np.quantile(compute, 0.999) * 1e6:.1f}",
         f"{compute.max() * 1e6:.1f}", str(len(compute)), f"{controller.period_s * 1e6:.0f}"),
    ]))
    c_law = _time_c_law(controller)
    if c_law is not None:
        print(table([
            ("LQR law per call", "Python command (median) [us]", "C catapult_lqr_command [us]", "ratio"),
            ("same design, same measurements", f"{np.median(compute) * 1e6:.2f}", f"{c_law * 1e6:.4f}",
             f"{np.median(compute) / c_law:.0f}"),
        ]))
    return 0


_TIMING = r"""
#include <stdio.h>
#include <time.h>
#include "catapult_lqr.h"
#include "measurements.h"
int main(void) {
    catapult_lqr_state state;
    struct timespec a, b;
    double sink = 0.0;
    long r, k;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (r = 0; r < REPEAT; r++) {
        catapult_lqr_start(&state, 0.0);
        for (k = 0; k < N_MEAS; k++) sink += catapult_lqr_command(&state, MEAS_S[k], MEAS_V[k]);
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.9g %g\n", ((b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec)) / (REPEAT * (double)N_MEAS), sink);
    return 0;
}
"""


def _time_c_law(controller: LqrController) -> float | None:
    """Seconds per ``catapult_lqr_command`` call (gcc -O2), or None without gcc."""
    if shutil.which("gcc") is None:
        return None
    ref = controller.design.reference
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        write_lqr_c(controller.design, folder)
        n = len(ref.position_m)
        (folder / "measurements.h").write_text(
            f"#define N_MEAS {n}\n#define REPEAT 2000\n"
            f"static const double MEAS_S[N_MEAS] = {{{', '.join(repr(float(v)) for v in ref.position_m)}}};\n"
            f"static const double MEAS_V[N_MEAS] = {{{', '.join(repr(float(v) + 0.01) for v in ref.speed_mps)}}};\n")
        (folder / "timing.c").write_text(_TIMING)
        subprocess.run(["gcc", "-std=c99", "-O2", "-D_POSIX_C_SOURCE=199309L", "-I", tmp, str(folder / "timing.c"),
                        str(folder / "catapult_lqr.c"), "-o", str(folder / "timing")], check=True)
        out = subprocess.run([str(folder / "timing")], capture_output=True, text=True, check=True)
        return float(out.stdout.split()[0])


if __name__ == "__main__":
    sys.exit(main())
