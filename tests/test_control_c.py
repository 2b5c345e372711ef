"""The launch laws as C (catapult.control.codegen: the LQR, the MPC) closing the loop on the C model of generated/c/."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from catapult.control import LqrController, MpcController
from catapult.control.codegen import MPC_CFLAGS, MPC_STEP_CFLAGS, write_lqr_c, write_mpc_c
from catapult.model.equilibrium import initial_state, rest_equilibrium
from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.runtime.functions import generated_dir
from catapult.simulate import simulate_launch
from derivation.codegen_c import STRICT_CFLAGS

# A fixed-step closed loop in C: the same sampling, latency and zero-order hold as catapult.simulate.closed_loop,
# every interval of constant command 4 classical Runge-Kutta steps of catapult_cart_ode, the release (the track
# position reaching the end of the powered section) located by bisection to 1e-13 s.
DRIVER = r"""
#include <stdio.h>
#include "catapult_model.h"
#include "closed_loop_case.h" /* the pair, and the law: LAW_HEADER, LAW_STATE, LAW_START, LAW_COMMAND, ... */
#include LAW_HEADER

static const casadi_real *ode_arg[catapult_cart_ode_SZ_ARG + 1];
static casadi_real *ode_res[catapult_cart_ode_SZ_RES + 1];
static casadi_int ode_iw[catapult_cart_ode_SZ_IW + 1];
static casadi_real ode_w[catapult_cart_ode_SZ_W + 1];
static const casadi_real *out_arg[catapult_cart_outputs_SZ_ARG + 1];
static casadi_real *out_res[catapult_cart_outputs_SZ_RES + 1];
static casadi_int out_iw[catapult_cart_outputs_SZ_IW + 1];
static casadi_real out_w[catapult_cart_outputs_SZ_W + 1];
static const double p[CATAPULT_NP] = CASE_P;

static void rhs(const double *x, double thrust, double *xdot) {
    double u[2];
    u[CATAPULT_CART_ODE_U_F_MOTOR] = thrust;
    u[CATAPULT_CART_ODE_U_T_UAV] = CASE_UAV_THRUST_N;
    ode_arg[CATAPULT_CART_ODE_X_INDEX] = x;
    ode_arg[CATAPULT_CART_ODE_U_INDEX] = u;
    ode_arg[CATAPULT_CART_ODE_P_INDEX] = p;
    ode_res[CATAPULT_CART_ODE_XDOT_INDEX] = xdot;
    catapult_cart_ode(ode_arg, ode_res, ode_iw, ode_w, 0);
}

static void advance(const double *x0, double thrust, double h, double *x) {
    double k1[12], k2[12], k3[12], k4[12], y[12], step = h / 4;
    int i, j;
    for (i = 0; i < 12; i++) x[i] = x0[i];
    for (j = 0; j < 4; j++) {
        rhs(x, thrust, k1);
        for (i = 0; i < 12; i++) y[i] = x[i] + step / 2 * k1[i];
        rhs(y, thrust, k2);
        for (i = 0; i < 12; i++) y[i] = x[i] + step / 2 * k2[i];
        rhs(y, thrust, k3);
        for (i = 0; i < 12; i++) y[i] = x[i] + step * k3[i];
        rhs(y, thrust, k4);
        for (i = 0; i < 12; i++) x[i] = x[i] + step / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
}

static void track(const double *x, double *along) {
    double u[2] = {0.0, CASE_UAV_THRUST_N};
    int i;
    out_arg[CATAPULT_CART_OUTPUTS_X_INDEX] = x;
    out_arg[CATAPULT_CART_OUTPUTS_U_INDEX] = u;
    out_arg[CATAPULT_CART_OUTPUTS_P_INDEX] = p;
    for (i = 0; i < catapult_cart_outputs_SZ_RES; i++) out_res[i] = 0;
    out_res[CATAPULT_CART_OUTPUTS_TRACK_INDEX] = along;
    catapult_cart_outputs(out_arg, out_res, out_iw, out_w, 0);
}

/* Integrate one interval; 1 and the release time and speed when the release falls inside it. */
static int piece(double *x, double thrust, double t, double h, double *t_rel, double *v_rel) {
    double x1[12], along[4], a = 0.0, b = h, mid;
    int i;
    advance(x, thrust, h, x1);
    track(x1, along);
    if (along[CATAPULT_TRACK_X_M] < CASE_RELEASE_POSITION_M) {
        for (i = 0; i < 12; i++) x[i] = x1[i];
        return 0;
    }
    while (b - a > 1e-13) {
        mid = (a + b) / 2;
        advance(x, thrust, mid, x1);
        track(x1, along);
        if (along[CATAPULT_TRACK_X_M] < CASE_RELEASE_POSITION_M) a = mid; else b = mid;
    }
    advance(x, thrust, b, x1);
    track(x1, along);
    *t_rel = t + b;
    *v_rel = along[CATAPULT_TRACK_XDOT_M];
    return 1;
}

int main(void) {
    double x[12] = CASE_X0, along[4], applied = CASE_HOLDING_THRUST_N, command, t_rel = 0, v_rel = 0;
    static LAW_STATE state;
    long k;
    LAW_START(&state, CASE_HOLDING_THRUST_N);
    for (k = 0; k < 100000; k++) {
        double t_k = k * LAW_PERIOD_S, t_sw = t_k + LAW_LATENCY_S;
        double t_next = (k + 1) * LAW_PERIOD_S;
        track(x, along);
        command = LAW_COMMAND(&state, along[CATAPULT_TRACK_X_M], along[CATAPULT_TRACK_XDOT_M]);
        if (piece(x, applied, t_k, t_sw - t_k, &t_rel, &v_rel)) break;
        applied = command;
        if (piece(x, applied, t_sw, t_next - t_sw, &t_rel, &v_rel)) break;
    }
    printf("%.17g %.17g\n", t_rel, v_rel);
    return 0;
}
"""


#: The two laws' C: header, state type, functions and timing macros (catapult.control.codegen).
LAWS = {
    "lqr": {"LAW_HEADER": '"catapult_lqr.h"', "LAW_STATE": "catapult_lqr_state", "LAW_START": "catapult_lqr_start",
            "LAW_COMMAND": "catapult_lqr_command", "LAW_PERIOD_S": "CATAPULT_LQR_PERIOD_S",
            "LAW_LATENCY_S": "CATAPULT_LQR_LATENCY_S"},
    "mpc": {"LAW_HEADER": '"catapult_mpc.h"', "LAW_STATE": "catapult_mpc_state", "LAW_START": "catapult_mpc_start",
            "LAW_COMMAND": "catapult_mpc_command", "LAW_PERIOD_S": "CATAPULT_MPC_PERIOD_S",
            "LAW_LATENCY_S": "CATAPULT_MPC_LATENCY_S"},
}


def _case_header(config: CatapultConfig, law: str) -> str:
    def c_array(values: np.ndarray) -> str:
        return "{" + ", ".join(repr(float(v)) for v in values) + "}"

    holding = float(rest_equilibrium(config).u[0]) / config.motor.force_factor
    macros = "".join(f"#define {name} {value}\n" for name, value in LAWS[law].items())
    return (f"#define CASE_X0 {c_array(initial_state(config))}\n#define CASE_P {c_array(model_vector(config))}\n"
            f"#define CASE_UAV_THRUST_N {config.launch.uav_thrust_N!r}\n"
            f"#define CASE_RELEASE_POSITION_M {config.track.powered_length_m!r}\n"
            f"#define CASE_HOLDING_THRUST_N {holding!r}\n{macros}")


def _build(folder: Path, law: str) -> Path:
    """The closed loop's executable: the driver and the model under the strict flags, the law under its own."""
    exe, objects = folder / "closed_loop", []
    units = [("closed_loop.c", STRICT_CFLAGS), ("catapult_model.c", STRICT_CFLAGS)]
    units += [("catapult_lqr.c", STRICT_CFLAGS)] if law == "lqr" else \
        [("catapult_mpc.c", MPC_CFLAGS), ("catapult_mpc_step.c", MPC_STEP_CFLAGS)]
    for source, flags in units:
        obj = folder / (source[:-2] + ".o")
        build = subprocess.run(["gcc", *flags, "-O2", "-I", str(folder), "-c", str(folder / source), "-o", str(obj)],
                               capture_output=True, text=True, check=False)
        assert build.returncode == 0, build.stderr
        objects.append(str(obj))
    subprocess.run(["gcc", *objects, "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    return exe


@pytest.mark.slow
@pytest.mark.parametrize("law", ["lqr", "mpc"])
def test_c_law_on_the_c_model_reproduces_the_python_closed_loop(tmp_path: Path, law: str) -> None:
    # Reference: the Python closed loop (catapult.simulate.closed_loop with the compiled CasADi law) on a perturbed
    # pair, without measurement noise: the same held-step arithmetic in C gives the same release speed to
    # 1e-6 m/s (what remains: rounding, and the event brackets, 1e-9 s in Python against 1e-13 s here).
    nominal = with_values(CatapultConfig(), {"control.speed_noise_mps": 0.0, "control.position_noise_m": 0.0})
    plant = with_values(nominal, {"motor.force_factor": 1.0, "uav.mass_kg": 2.1, "launch.uav_thrust_N": 7.0})
    controller = (LqrController if law == "lqr" else MpcController).for_launch(nominal)
    python = simulate_launch(plant, controller=controller).summary
    folder = tmp_path / "c"
    shutil.copytree(generated_dir() / "c", folder)
    (write_lqr_c if law == "lqr" else write_mpc_c)(controller.design, folder)
    (folder / "closed_loop_case.h").write_text(_case_header(plant, law))
    (folder / "closed_loop.c").write_text(DRIVER)
    exe = _build(folder, law)
    run = subprocess.run([str(exe)], capture_output=True, text=True, check=True, timeout=120)
    t_rel, v_rel = (float(v) for v in run.stdout.split())
    assert v_rel == pytest.approx(python["release_speed_mps"], abs=1e-6)
    assert t_rel == pytest.approx(python["release_time_s"], abs=1e-8)
    assert abs(v_rel - controller.target_speed_mps) < 0.05  # and the C law did correct the perturbation
