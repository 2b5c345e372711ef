"""The MPC step per sample: compiled CasADi from Python, generated C, and an Opti + IPOPT peer, in one run.

Run from the repository root::

    .venv/bin/python benchmarks/bench_mpc.py [--repeat 20] [--peer-every 10]

One closed-loop launch of the default pair with a 3 % weaker motor and a 10 % heavier UAV (encoder noise on) under
:class:`catapult.control.MpcController` (20 intervals, the default ``[control]`` table) gives the measurements
of every sample. Then, on those measurements:

1. **Python (compiled)**: ``MpcController.command`` per sample (noise, the compiled step through
   :mod:`catapult.runtime.compiled`, limits), as the closed loop timed it (median, 99.9 %, worst);
2. **C**: :func:`catapult.control.codegen.write_mpc_c` built with ``gcc -O2``, ``catapult_mpc_command`` timed
   call by call (``clock_gettime``) over the launch's measurements, ``--repeat`` times (median, worst);
3. **the peer**: the shrinking-horizon MPC a user would write with ``casadi.Opti``: the same reduced model (the
   same tables, the same Heun step on the kinetic energy over the same 20 equal intervals to the release), the
   same tracking cost, the release speed as an equality, the force and slew bounds, solved to convergence by
   IPOPT (warm-started from its previous solution, ``print_level 0``) at every ``--peer-every``-th sample from
   the same estimated state. Timed per solve (median, worst).

Prints the table with the ratios against the 1 ms sample period and against the peer. A script, not a test.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import table  # noqa: E402

from catapult.control import MpcController, Reference, design_mpc  # noqa: E402
from catapult.control.codegen import MPC_CFLAGS, MPC_STEP_CFLAGS, write_mpc_c  # noqa: E402
from catapult.control.mpc import TABLE_COLUMNS  # noqa: E402
from catapult.model.parameters import CatapultConfig, with_values  # noqa: E402
from catapult.simulate import simulate_launch  # noqa: E402
from catapult.simulate.closed_loop import Measurement  # noqa: E402

_TIMING = r"""
#include <stdio.h>
#include <time.h>
#include "catapult_mpc.h"
#include "measurements.h"
static double elapsed(struct timespec a, struct timespec b) {
    return (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
}
int main(void) {
    static catapult_mpc_state state;
    struct timespec a, b;
    double sink = 0.0;
    long r, k;
    for (r = 0; r < REPEAT; r++) {
        catapult_mpc_start(&state, 0.0);
        for (k = 0; k < N_MEAS; k++) {
            clock_gettime(CLOCK_MONOTONIC, &a);
            sink += catapult_mpc_command(&state, MEAS_S[k], MEAS_V[k]);
            clock_gettime(CLOCK_MONOTONIC, &b);
            printf("%.9g\n", elapsed(a, b));
        }
    }
    fprintf(stderr, "%g %ld\n", sink, state.failures);
    return 0;
}
"""


def _c_times(controller: MpcController, s: np.ndarray, v: np.ndarray, repeat: int) -> np.ndarray | None:
    """Seconds of every ``catapult_mpc_command`` call (gcc -O2), or None without gcc."""
    if shutil.which("gcc") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        write_mpc_c(controller.design, folder)
        (folder / "measurements.h").write_text(
            f"#define N_MEAS {len(s)}\n#define REPEAT {repeat}\n"
            f"static const double MEAS_S[N_MEAS] = {{{', '.join(repr(float(x)) for x in s)}}};\n"
            f"static const double MEAS_V[N_MEAS] = {{{', '.join(repr(float(x)) for x in v)}}};\n")
        (folder / "timing.c").write_text(_TIMING)
        subprocess.run(["gcc", *MPC_STEP_CFLAGS, "-O2", "-c", "catapult_mpc_step.c", "-o", "step.o"], cwd=folder,
                       check=True)
        subprocess.run(["gcc", *MPC_CFLAGS, "-O2", "-D_POSIX_C_SOURCE=199309L", "timing.c", "catapult_mpc.c",
                        "step.o", "-lm", "-o", "timing"], cwd=folder, check=True)
        out = subprocess.run([str(folder / "timing")], capture_output=True, text=True, check=True)
        return np.array([float(x) for x in out.stdout.split()])


class OptiPeer:
    """The shrinking-horizon MPC written with ``casadi.Opti`` and IPOPT on the same reduced model."""

    def __init__(self, controller: MpcController) -> None:
        design = controller.design
        s = design.settings
        n, width = design.nodes, len(TABLE_COLUMNS)
        columns = design.table.reshape(-1, width)
        knots = list(design.knots_m)
        lookups = [ca.interpolant(f"peer_{name}", "linear", [knots], list(columns[:, i]))
                   for i, name in enumerate(TABLE_COLUMNS)]
        opti = ca.Opti()
        self.s0, self.v0, self.d, self.prev = (opti.parameter() for _ in range(4))
        force, speed = opti.variable(n), opti.variable(n + 1)
        release, target = design.release_position_m, design.reference.release_speed_mps
        ds = (release - self.s0) / n

        def ref(i: int, at: ca.MX) -> ca.MX:
            return lookups[i](ca.fmin(ca.fmax(at, knots[0]), knots[-1]))

        def accel(at: ca.MX, v: ca.MX, f: ca.MX) -> ca.MX:
            return ref(1, at) + ref(3, at) * (v - ref(0, at)) + ref(4, at) * (f - ref(2, at)) + self.d

        cost = 0
        opti.subject_to(speed[0] == self.v0)
        for j in range(n):
            a_j, b_j = self.s0 + j * ds, self.s0 + (j + 1) * ds
            energy = 0.5 * speed[j] ** 2
            k1 = accel(a_j, speed[j], force[j])
            trial = ca.sqrt(ca.fmax(2 * (energy + ds * k1), 1e-6))
            k2 = accel(b_j, trial, force[j])
            opti.subject_to(0.5 * speed[j + 1] ** 2 == energy + ds * (k1 + k2) / 2)
            cost += ((force[j] - ref(2, a_j)) / s.mpc_thrust_scale_N) ** 2
            if 0 < j:
                cost += ((speed[j] - ref(0, a_j)) / s.mpc_speed_scale_mps) ** 2
                dt = 2 * ds / (speed[j - 1] + speed[j])
                opti.subject_to(opti.bounded(-s.max_slew_Nps * dt, force[j] - force[j - 1], s.max_slew_Nps * dt))
        opti.subject_to(speed[n] == target)
        opti.subject_to(opti.bounded(-s.max_force_N, force, s.max_force_N))
        opti.subject_to(opti.bounded(self.prev - s.max_slew_Nps * s.period_s, force[0],
                                     self.prev + s.max_slew_Nps * s.period_s))
        opti.subject_to(speed >= 0)
        opti.minimize(cost)
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        self.opti, self.force, self.speed, self.n = opti, force, speed, n
        self.reference = design.reference

    def solve(self, s0: float, v0: float, d: float, previous: float) -> tuple[float, float, bool]:
        """One re-solve from ``(s0, v0)``: (seconds, first thrust, success)."""
        opti = self.opti
        opti.set_value(self.s0, s0)
        opti.set_value(self.v0, v0)
        opti.set_value(self.d, d)
        opti.set_value(self.prev, previous)
        if not hasattr(self, "_last"):
            opti.set_initial(self.force, np.interp(np.linspace(s0, self.reference.release_position_m, self.n),
                                                   self.reference.position_m, self.reference.thrust_N))
            opti.set_initial(self.speed, np.linspace(max(v0, 0.1), self.reference.release_speed_mps, self.n + 1))
        else:
            opti.set_initial(self.force, self._last[0])
            opti.set_initial(self.speed, self._last[1])
        start = time.perf_counter()
        try:
            sol = opti.solve()
            ok = True
            values = (sol.value(self.force), sol.value(self.speed))
        except RuntimeError:
            ok = False
            values = (opti.debug.value(self.force), opti.debug.value(self.speed))
        elapsed = time.perf_counter() - start
        self._last = values
        return elapsed, float(values[0][0]), ok


def _row(name: str, times: np.ndarray, period: float, peer: float | None) -> tuple[str, ...]:
    median, worst = float(np.median(times)), float(np.max(times))
    return (name, f"{median * 1e6:.1f}", f"{np.quantile(times, 0.999) * 1e6:.1f}", f"{worst * 1e6:.1f}",
            f"{median / period:.3f}", "-" if peer is None else f"{peer / median:.0f}", str(len(times)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--peer-every", type=int, default=10)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, nproc {os.cpu_count()}, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    nominal = CatapultConfig()
    controller = MpcController(design_mpc(Reference.of_launch(nominal)))
    plant = with_values(nominal, {"motor.force_factor": 0.97, "uav.mass_kg": nominal.uav.mass_kg * 1.1})
    simulate_launch(plant, controller=controller)  # warm-up: every library built and loaded
    result = simulate_launch(plant, controller=controller)
    record, period = result.control, controller.period_s
    print(f"launch: release-speed error {result.summary['release_speed_error_mps']:+.2e} m/s, "
          f"{len(record.t)} samples, QP failures {result.summary['controller_failures']}")
    # The peer re-solves from the MPC's own estimated state at every --peer-every-th sample.
    quiet = MpcController(controller.design)
    quiet.start(0.0)
    peer, peer_times, peer_fail, states = OptiPeer(controller), [], 0, []
    for k, (t, s, v) in enumerate(zip(record.t, record.position_m, record.speed_mps, strict=True)):
        previous = quiet._previous
        quiet.command(Measurement(t, s, v, (0.0,) * 4))
        if k % args.peer_every == 0 and s < controller.design.release_position_m - 0.05:
            states.append((s, quiet._memory[0], quiet._memory[1], previous))
    for s, v, d, previous in states:
        elapsed, _, ok = peer.solve(s, v, d, previous)
        peer_times.append(elapsed)
        peer_fail += not ok
    peer_times = np.array(peer_times)
    peer_median = float(np.median(peer_times))
    c_times = _c_times(controller, record.position_m, record.speed_mps, args.repeat)
    rows = [("MPC step per sample", "median [us]", "99.9 % [us]", "worst [us]", "median / period",
             "peer / median", "samples")]
    rows.append(_row("Python: command (compiled CasADi step)", record.compute_s, period, peer_median))
    if c_times is not None:
        rows.append(_row("C: catapult_mpc_command (gcc -O2)", c_times, period, peer_median))
    rows.append(_row(f"peer: Opti + IPOPT re-solve ({peer_fail} failed)", peer_times, period, None))
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
