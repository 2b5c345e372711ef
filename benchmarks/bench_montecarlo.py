"""Throughput of Monte Carlo launches: in-process, 1 and 2 local Dask workers, against a serial solve_ivp loop.

Run from the repository root::

    .venv/bin/python benchmarks/bench_montecarlo.py [--samples 1000] [--baseline-samples 40]

The study: the default launch (constant acceleration, section 8 of the paper) with the levitation law's
reference force normal (10 %), the cart's mass uniform (+-5 %) and the UAV's centre of mass truncated
normal (sd 5 mm, within +-10 mm), a Latin hypercube of ``--samples`` points, seed 1.

What is timed:

- ``catapult.studies.run_study`` in-process (``workers=1``), and on a local ``dask.distributed`` cluster of
  1 and 2 single-threaded worker processes, connected through ``scheduler=`` so that the cluster's start-up
  (reported on its own) and each worker's first load of the functions (a warm-up chunk) are not part of
  the launches' time; launches per second, and the scaling efficiency ``rate(2) / (2 rate(1))``;
- the per-task overhead of the distributed path: ``--tasks`` empty chunks (:func:`run_chunk` of no sample)
  submitted and gathered on the 2-worker cluster, wall time per task;
- the peer: a serial loop of ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8, atol 1e-10) over the first
  ``--baseline-samples`` samples of the same design, on the same model lambdified from the derivation
  (``bench_simulate.NumpyLaunch``: the same launch logic, release, braking and free flight); its release
  speeds are checked against the study's to 1e-6.

It then estimates, on paper, a 10^6-launch study on 64 cores from the measured per-launch cost, the per-task
overhead and the 2-worker efficiency. A script, not a test: it prints tables, exit 0 (1 when the release
speeds disagree).
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import table  # noqa: E402
from bench_simulate import NumpyLaunch  # noqa: E402

from catapult.model.parameters import config_to_dict, with_values  # noqa: E402
from catapult.simulate import initial_state  # noqa: E402
from catapult.studies import design_values, load_study, run_chunk, run_study  # noqa: E402
from catapult.studies.montecarlo import MAX_CHUNK  # noqa: E402

STUDY = {
    "uncertainty": {
        "levitation.reference_force_N": {"distribution": "normal", "relative_sd": 0.1},
        "cart.mass_kg": {"distribution": "uniform", "relative_half_width": 0.05},
        "uav.cg_x_m": {"distribution": "truncated_normal", "sd": 0.005, "lower": -0.01, "upper": 0.01},
    },
}
SEED = 1


def _cluster(workers: int):
    from distributed import Client, LocalCluster

    os.environ.update({"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    client.wait_for_workers(workers)
    started = time.perf_counter() - t0
    return cluster, client, started


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000, help="launches per engine")
    parser.add_argument("--baseline-samples", type=int, default=40, help="launches of the solve_ivp loop")
    parser.add_argument("--tasks", type=int, default=200, help="empty tasks for the per-task overhead")
    args = parser.parse_args(argv)
    print(f"machine: {platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f} (1 min)")
    study = load_study(STUDY)
    n = args.samples
    rows = [("engine", "start-up [s]", "launches", "wall [s]", "launches/s", "failures")]
    rates: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        warm = run_study(study, 2, SEED + 1, Path(tmp) / "warm", workers=1, sampling="lhs", progress=None,
                         figures=False)  # loads the functions in this process
        del warm
        t0 = time.perf_counter()
        serial = run_study(study, n, SEED, Path(tmp) / "serial", workers=1, sampling="lhs", progress=None,
                           figures=False)
        wall = time.perf_counter() - t0
        rates["serial"] = n / wall
        failures = sum(r["status"] != "ok" for r in serial.rows)
        rows.append(("in-process (workers=1)", "0", str(n), f"{wall:.1f}", f"{rates['serial']:.1f}", str(failures)))
        overhead = None
        for k in (1, 2):
            cluster, client, started = _cluster(k)
            try:
                config_data = config_to_dict(study.config)
                values = design_values(study, k, SEED + 2, "lhs")
                warmups = [client.submit(run_chunk, config_data, study.fields, [i], values[[i]].tolist(), None, {},
                                         None, pure=False, workers=[w])
                           for i, w in enumerate(client.scheduler_info()["workers"])]
                client.gather(warmups)
                t0 = time.perf_counter()
                result = run_study(study, n, SEED, Path(tmp) / f"local{k}", scheduler=cluster.scheduler_address,
                                   sampling="lhs", progress=None, figures=False)
                wall = time.perf_counter() - t0
                if result.rows != serial.rows:
                    print(f"local {k}: the table differs from the in-process one")
                    return 1
                rates[f"local{k}"] = n / wall
                rows.append((f"local dask, {k} worker{'s' if k > 1 else ''}", f"{started:.1f}", str(n),
                             f"{wall:.1f}", f"{rates[f'local{k}']:.1f}", str(failures)))
                if k == 2:
                    t0 = time.perf_counter()
                    futures = client.map(run_chunk, [config_data] * args.tasks, [study.fields] * args.tasks,
                                         [[]] * args.tasks, [[]] * args.tasks, pure=False)
                    client.gather(futures)
                    overhead = (time.perf_counter() - t0) / args.tasks
            finally:
                client.close()
                cluster.close()
    numpy_launch = NumpyLaunch()
    # The samples whose launch ran to a release (a rejected one, such as "cannot levitate", has no peer run).
    ran = [r for r in serial.rows if r["release_speed_mps"] is not None][: args.baseline_samples]
    values = np.array([[r[f] for f in study.fields] for r in ran])
    t0 = time.perf_counter()
    base_speeds = []
    for sample in values:
        config = with_values(study.config, dict(zip(study.fields, sample.tolist(), strict=True)))
        base_speeds.append(numpy_launch.run(config, initial_state(config), "RK45")["release_speed_mps"])
    wall = time.perf_counter() - t0
    rates["solve_ivp"] = len(values) / wall
    rows.append(("serial solve_ivp RK45 loop (lambdify)", f"{numpy_launch.t_derive + numpy_launch.t_lambdify:.1f}",
                 str(len(values)), f"{wall:.1f}", f"{rates['solve_ivp']:.2f}", ""))
    ours = np.array([r["release_speed_mps"] for r in ran], dtype=float)
    diff = float(np.max(np.abs(ours / np.array(base_speeds) - 1.0)))
    print()
    print(table(rows))
    efficiency = rates["local2"] / (2.0 * rates["local1"])
    cost = 1.0 / rates["local1"]
    chunk = MAX_CHUNK
    assert overhead is not None
    t64 = 1e6 * (cost + overhead / chunk) / (64 * efficiency)
    print()
    print(table([
        ("figure", "value"),
        ("scaling efficiency rate(2) / (2 rate(1))", f"{efficiency:.2f}"),
        ("per-task overhead, distributed (2 workers)", f"{1e3 * overhead:.1f} ms"),
        ("in-process / solve_ivp loop", f"{rates['serial'] / rates['solve_ivp']:.0f}x"),
        ("2 local workers / solve_ivp loop", f"{rates['local2'] / rates['solve_ivp']:.0f}x"),
        ("release speed vs solve_ivp (max relative)", f"{diff:.1e}"),
        (f"10^6 launches on 64 cores (chunks of {chunk}, efficiency {efficiency:.2f}), on paper",
         f"{t64:.0f} s = {t64 / 60:.1f} min"),
    ]))
    print(f"\nload average after the runs: {os.getloadavg()[0]:.2f} (1 min)")
    return 0 if diff <= 1e-6 else 1


if __name__ == "__main__":
    raise SystemExit(main())
