"""The MPC law as generated C (catapult.control.codegen.write_mpc_c) against the Python controller."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from catapult.control import MpcController, Reference, design_mpc
from catapult.control.codegen import MPC_CFLAGS, MPC_STEP_CFLAGS, write_mpc_c
from catapult.model.parameters import CatapultConfig, with_values
from catapult.simulate import simulate_launch

MAIN = r"""
#include <stdio.h>
#include "catapult_mpc.h"
#include "measurements.h"
int main(void) {
    static catapult_mpc_state state;
    long k;
    catapult_mpc_start(&state, HOLD);
    for (k = 0; k < N_MEAS; k++) printf("%.17g\n", catapult_mpc_command(&state, MEAS_S[k], MEAS_V[k]));
    printf("%ld\n", state.failures);
    return 0;
}
"""


def _array(values: np.ndarray) -> str:
    return ", ".join(repr(float(v)) for v in values)


@pytest.mark.slow
def test_generated_c_reproduces_the_python_mpc(tmp_path: Path) -> None:
    # Reference: the Python controller (the compiled CasADi step through catapult.runtime.compiled, the limits
    # in Python) on the same measurements; the C is CasADi's C of the same Function plus catapult_mpc.c, so the
    # commands agree to round-off: 1e-9 N (they differ only in the compiler's floating-point contractions).
    assert shutil.which("gcc"), "gcc is needed to build the generated C"
    nominal = with_values(CatapultConfig(), {"control.speed_noise_mps": 0.0, "control.position_noise_m": 0.0})
    design = design_mpc(Reference.of_launch(nominal))
    plant = with_values(nominal, {"motor.force_factor": 0.97, "uav.mass_kg": nominal.uav.mass_kg * 1.1})
    record = simulate_launch(plant, controller=MpcController(design)).control
    # The default pair rests on its magnets with no thrust: the launch's first command is one slew step from 0.
    hold = 0.0
    assert record.command_N[0] == pytest.approx(design.settings.max_slew_Nps * design.settings.period_s)
    law = MpcController(design)
    law.start(hold)
    from catapult.simulate.closed_loop import Measurement

    python = np.array([law.command(Measurement(t, s, v, (0.0,) * 4))
                       for t, s, v in zip(record.t, record.position_m, record.speed_mps, strict=True)])
    write_mpc_c(design, tmp_path)
    (tmp_path / "measurements.h").write_text(
        f"#define N_MEAS {len(record.t)}\n#define HOLD {hold!r}\n"
        f"static const double MEAS_S[N_MEAS] = {{{_array(record.position_m)}}};\n"
        f"static const double MEAS_V[N_MEAS] = {{{_array(record.speed_mps)}}};\n")
    (tmp_path / "main.c").write_text(MAIN)
    exe = tmp_path / "mpc"
    subprocess.run(["gcc", *MPC_STEP_CFLAGS, "-O2", "-c", "catapult_mpc_step.c", "-o", "step.o"], cwd=tmp_path,
                   check=True, capture_output=True)
    subprocess.run(["gcc", *MPC_CFLAGS, "-O2", "main.c", "catapult_mpc.c", "step.o", "-lm", "-o", str(exe)],
                   cwd=tmp_path, check=True, capture_output=True)
    # No heap and no I/O in the drive's code: the two objects call nothing but libm and memset/memcpy
    # (nm lists the symbols an object leaves to the linker).
    subprocess.run(["gcc", *MPC_CFLAGS, "-O2", "-c", "catapult_mpc.c", "-o", "law.o"], cwd=tmp_path, check=True,
                   capture_output=True)
    assert shutil.which("nm"), "nm (binutils) is needed to list the objects' symbols"
    undefined = set()
    for obj in ("step.o", "law.o"):
        listed = subprocess.run(["nm", "-u", obj], cwd=tmp_path, check=True, capture_output=True, text=True).stdout
        undefined |= {line.split()[-1] for line in listed.splitlines() if line.strip()}
    allowed = {"exp", "fmax", "fmin", "fabs", "sqrt", "floor", "ceil", "log", "pow", "memset", "memcpy",
               "catapult_mpc_step"}
    assert undefined <= allowed, f"the MPC's C calls {sorted(undefined - allowed)}"
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    c_commands = np.array([float(v) for v in out[:-1]])
    np.testing.assert_allclose(c_commands, python, rtol=0, atol=1e-9)
    assert int(out[-1]) == law.failures == 0
    # The closed loop flew these commands: the Python law is the one of the launch.
    np.testing.assert_allclose(python, record.command_N, atol=1e-9)
