"""The launch laws as C99 for the launcher's drive: the LQR's tables and law, the MPC's step, the motor's limits.

:func:`write_mpc_c` writes the MPC (:mod:`catapult.control.mpc`): CasADi's C of its step Function with the QP
solver (``catapult_mpc_step.c``) and ``catapult_mpc.c`` around it (the design's tables, the caller-owned memory
and work arrays, the failure count, the limits); see its docstring and the header it writes.

:func:`write_lqr_c` writes ``catapult_lqr.h`` and ``catapult_lqr.c`` for one :class:`~catapult.control.lqr.LqrDesign`:
the knots (reference positions), the feedforward thrust, the reference speed and the gain at each knot as
``static const`` tables, and

``double catapult_lqr_command(catapult_lqr_state *state, double position_m, double speed_mps)``,

the law of :mod:`catapult.control.lqr` (the tables linear between the knots, held beyond them), then the slew
clip around the previous command and the force clip of :class:`~catapult.control.controller.LaunchController`,
in the same order and arithmetic. No heap, no global state (the previous command lives in the caller's
``catapult_lqr_state``), every symbol prefixed ``catapult_lqr_`` / ``CATAPULT_LQR_``; it builds with
``gcc -std=c99 -Wall -Wextra -Werror -pedantic`` beside the model library of ``generated/c/``. The encoder's
noise is the sensor's, not the law's: the C takes the measurement as it comes.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from catapult.contract.atomic import write_text_atomic
from catapult.control.lqr import LqrDesign
from catapult.control.mpc import MpcDesign

__all__ = ["MPC_CFLAGS", "MPC_CODEGEN_OPTIONS", "MPC_STEP_CFLAGS", "write_lqr_c", "write_mpc_c"]

_HEADER = """/* catapult_lqr.h: the position-scheduled LQR launch law (catapult.control.lqr), {n} knots.
 * Written by catapult.control.codegen.write_lqr_c for one design; units SI.
 *
 * Every sample (period CATAPULT_LQR_PERIOD_S) the drive measures the track position s [m] and speed v [m/s]
 * and calls catapult_lqr_command, whose result is applied CATAPULT_LQR_LATENCY_S later and held:
 *   F = F_ff(s) - K(s) (v - v_ref(s))            (tables linear between the knots, held beyond them)
 *   F = min(max(F, previous - CATAPULT_LQR_MAX_STEP_N), previous + CATAPULT_LQR_MAX_STEP_N)   (slew)
 *   F = min(max(F, -CATAPULT_LQR_MAX_FORCE_N), CATAPULT_LQR_MAX_FORCE_N)                     (force)
 * No heap, no global state: the previous command is the caller's catapult_lqr_state.
 */
#ifndef CATAPULT_LQR_H
#define CATAPULT_LQR_H

#define CATAPULT_LQR_N {n} /* knots */
#define CATAPULT_LQR_PERIOD_S {period!r} /* sample period [s] */
#define CATAPULT_LQR_LATENCY_S {latency!r} /* from a sample to its command's application [s] */
#define CATAPULT_LQR_MAX_FORCE_N {force!r} /* motor.max_force_N [N] */
#define CATAPULT_LQR_MAX_STEP_N {step!r} /* motor.max_slew_Nps * period [N per sample] */
#define CATAPULT_LQR_TARGET_SPEED_MPS {target!r} /* the reference's release speed [m/s] */

typedef struct {{
    double previous_N; /* the last command [N] */
}} catapult_lqr_state;

/* Before a launch: the previous command is the thrust held at rest [N]. */
void catapult_lqr_start(catapult_lqr_state *state, double holding_thrust_N);
/* The thrust command [N] of one sample from the measured position [m] and speed [m/s]. */
double catapult_lqr_command(catapult_lqr_state *state, double position_m, double speed_mps);

#endif
"""

_SOURCE = """/* catapult_lqr.c: the position-scheduled LQR launch law, {n} knots (see catapult_lqr.h). */
#include "catapult_lqr.h"

static const double catapult_lqr_knots_m[CATAPULT_LQR_N] = {{{knots}}};
static const double catapult_lqr_feedforward_N[CATAPULT_LQR_N] = {{{feedforward}}};
static const double catapult_lqr_speed_mps[CATAPULT_LQR_N] = {{{speed}}};
static const double catapult_lqr_gain_Nspm[CATAPULT_LQR_N] = {{{gain}}};

void catapult_lqr_start(catapult_lqr_state *state, double holding_thrust_N) {{
    state->previous_N = holding_thrust_N;
}}

double catapult_lqr_command(catapult_lqr_state *state, double position_m, double speed_mps) {{
    int lo = 0, hi = CATAPULT_LQR_N - 1;
    double s = position_m, f, g, v, a, wanted, previous = state->previous_N;
    if (s < catapult_lqr_knots_m[0]) s = catapult_lqr_knots_m[0];
    if (s > catapult_lqr_knots_m[CATAPULT_LQR_N - 1]) s = catapult_lqr_knots_m[CATAPULT_LQR_N - 1];
    while (hi - lo > 1) {{ /* the interval [knots[lo], knots[hi]] holding s */
        int mid = (lo + hi) / 2;
        if (catapult_lqr_knots_m[mid] <= s) lo = mid; else hi = mid;
    }}
    a = (s - catapult_lqr_knots_m[lo]) / (catapult_lqr_knots_m[hi] - catapult_lqr_knots_m[lo]);
    f = catapult_lqr_feedforward_N[lo] + a * (catapult_lqr_feedforward_N[hi] - catapult_lqr_feedforward_N[lo]);
    v = catapult_lqr_speed_mps[lo] + a * (catapult_lqr_speed_mps[hi] - catapult_lqr_speed_mps[lo]);
    g = catapult_lqr_gain_Nspm[lo] + a * (catapult_lqr_gain_Nspm[hi] - catapult_lqr_gain_Nspm[lo]);
    wanted = f - g * (speed_mps - v);
{limits}}}
"""


def _limits(prefix: str) -> str:
    """The C of the motor's limits after a law's ``wanted`` (as :class:`~catapult.control.controller.LaunchController`):
    the slew clip around ``previous``, the force clip, the command kept in ``state->previous_N`` and returned."""
    return _CLIPS.replace("PREFIX", prefix)


_CLIPS = """    if (wanted < previous - PREFIX_MAX_STEP_N) wanted = previous - PREFIX_MAX_STEP_N;
    if (wanted > previous + PREFIX_MAX_STEP_N) wanted = previous + PREFIX_MAX_STEP_N;
    if (wanted < -PREFIX_MAX_FORCE_N) wanted = -PREFIX_MAX_FORCE_N;
    if (wanted > PREFIX_MAX_FORCE_N) wanted = PREFIX_MAX_FORCE_N;
    state->previous_N = wanted;
    return wanted;
"""


def _array(values: np.ndarray) -> str:
    return ", ".join(repr(float(v)) for v in values)


def write_lqr_c(design: LqrDesign, folder: str | os.PathLike[str]) -> list[Path]:
    """Write ``catapult_lqr.h`` and ``catapult_lqr.c`` of ``design`` into ``folder`` (atomically); return them.

    Parameters
    ----------
    design : LqrDesign
        The gains and tables (:func:`catapult.control.design_lqr`).
    folder : str or path-like
        Where to write (created when missing), e.g. a copy of ``generated/c`` to build with the model.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    s = design.settings
    n = len(design.position_m)
    header = _HEADER.format(n=n, period=s.period_s, latency=s.latency_s, force=s.max_force_N,
                            step=s.max_slew_Nps * s.period_s, target=design.reference.release_speed_mps)
    source = _SOURCE.format(n=n, knots=_array(design.position_m), feedforward=_array(design.feedforward_N),
                            speed=_array(design.speed_mps), gain=_array(design.gain_Nspm),
                            limits=_limits("CATAPULT_LQR"))
    paths = [out / "catapult_lqr.h", out / "catapult_lqr.c"]
    write_text_atomic(paths[0], header)
    write_text_atomic(paths[1], source)
    return paths


_MPC_HEADER = """/* catapult_mpc.h: the shrinking-horizon MPC launch law (catapult.control.mpc),
 * {nodes} intervals, {knots} knots.
 * Written by catapult.control.codegen.write_mpc_c for one design; units SI.
 *
 * Every sample (period CATAPULT_MPC_PERIOD_S) the drive measures the track position s [m] and speed v [m/s]
 * and calls catapult_mpc_command, whose result is applied CATAPULT_MPC_LATENCY_S later and held. One call is
 * one real-time SQP iteration of the remaining launch (catapult_mpc_step.c: CasADi's C of the step Function
 * catapult.control.mpc.mpc_step_function with its QP solver qrqp), then the motor's limits:
 *   F = min(max(F, previous - CATAPULT_MPC_MAX_STEP_N), previous + CATAPULT_MPC_MAX_STEP_N)   (slew)
 *   F = min(max(F, -CATAPULT_MPC_MAX_FORCE_N), CATAPULT_MPC_MAX_FORCE_N)                     (force)
 * No heap, no global state: the step's memory (layout catapult.control.mpc.MEMORY_LAYOUT: speed estimate,
 * disturbance, last position, the command before the last, a fresh flag, then the plan's CATAPULT_MPC_N thrusts
 * and its CATAPULT_MPC_N node positions) and its work arrays live in the caller's catapult_mpc_state.
 * A step whose QP's KKT residual (info[0]) exceeds CATAPULT_MPC_QP_TOLERANCE, or whose solver gives up (the
 * step returns non-zero: then the last plan's thrust at s flies), counts in state->failures.
 */
#ifndef CATAPULT_MPC_H
#define CATAPULT_MPC_H

#include "catapult_mpc_step.h"

#define CATAPULT_MPC_N {nodes} /* horizon intervals */
#define CATAPULT_MPC_KNOTS {knots} /* reference knots */
#define CATAPULT_MPC_MEMORY {memory} /* entries of the step's memory */
#define CATAPULT_MPC_PERIOD_S {period!r} /* sample period [s] */
#define CATAPULT_MPC_LATENCY_S {latency!r} /* from a sample to its command's application [s] */
#define CATAPULT_MPC_MAX_FORCE_N {force!r} /* motor.max_force_N [N] */
#define CATAPULT_MPC_MAX_STEP_N {step!r} /* motor.max_slew_Nps * period [N per sample] */
#define CATAPULT_MPC_TARGET_SPEED_MPS {target!r} /* the reference's release speed [m/s] */
#define CATAPULT_MPC_QP_TOLERANCE {tolerance!r} /* largest KKT residual of an accepted step */
#define CATAPULT_MPC_SZ_ARG {sz_arg} /* the step's argument pointers */
#define CATAPULT_MPC_SZ_RES {sz_res} /* the step's result pointers */
#define CATAPULT_MPC_SZ_IW {sz_iw} /* the step's integer work */
#define CATAPULT_MPC_SZ_W {sz_w} /* the step's real work */

typedef struct {{
    double previous_N; /* the last command [N] */
    double memory[CATAPULT_MPC_MEMORY]; /* the step's memory (see above) */
    double info[5]; /* the last step's KKT residual, release slack [m/s], disturbance [m/s^2], its two parts */
    long failures; /* steps rejected or given up since catapult_mpc_start */
    casadi_int iw[CATAPULT_MPC_SZ_IW + 1];
    casadi_real w[CATAPULT_MPC_SZ_W + 1];
}} catapult_mpc_state;

/* Before a launch: the previous command is the thrust held at rest [N]; the plan the reference's. */
void catapult_mpc_start(catapult_mpc_state *state, double holding_thrust_N);
/* The thrust command [N] of one sample from the measured position [m] and speed [m/s]. */
double catapult_mpc_command(catapult_mpc_state *state, double position_m, double speed_mps);

#endif
"""

_MPC_SOURCE = """/* catapult_mpc.c: the shrinking-horizon MPC launch law (see catapult_mpc.h). */
#include "catapult_mpc.h"

static const double catapult_mpc_knots_m[CATAPULT_MPC_KNOTS] = {{{knots}}};
static const double catapult_mpc_table[{width} * CATAPULT_MPC_KNOTS] = {{{table}}};
static const double catapult_mpc_target[2] = {{{target}}};
static const double catapult_mpc_settings[{settings_n}] = {{{settings}}};
static const double catapult_mpc_initial[CATAPULT_MPC_MEMORY] = {{{initial}}};

void catapult_mpc_start(catapult_mpc_state *state, double holding_thrust_N) {{
    int i;
    for (i = 0; i < CATAPULT_MPC_MEMORY; i++) state->memory[i] = catapult_mpc_initial[i];
    state->memory[3] = holding_thrust_N;
    for (i = 0; i < 5; i++) state->info[i] = 0.0;
    state->previous_N = holding_thrust_N;
    state->failures = 0;
}}

static double catapult_mpc_last_plan(const catapult_mpc_state *state, double s) {{
    const double *plan = state->memory + {head}, *nodes = state->memory + {head} + CATAPULT_MPC_N;
    int j;
    if (s <= nodes[0]) return plan[0];
    for (j = 1; j < CATAPULT_MPC_N; j++)
        if (s < nodes[j]) return plan[j - 1] + (s - nodes[j - 1]) * (plan[j] - plan[j - 1]) / (nodes[j] - nodes[j - 1]);
    return plan[CATAPULT_MPC_N - 1];
}}

double catapult_mpc_command(catapult_mpc_state *state, double position_m, double speed_mps) {{
    const casadi_real *arg[CATAPULT_MPC_SZ_ARG + 1];
    casadi_real *res[CATAPULT_MPC_SZ_RES + 1];
    double y[2], previous = state->previous_N, wanted, next[CATAPULT_MPC_MEMORY];
    int i;
    y[0] = position_m;
    y[1] = speed_mps;
    arg[0] = y; arg[1] = &previous; arg[2] = state->memory; arg[3] = catapult_mpc_knots_m;
    arg[4] = catapult_mpc_table; arg[5] = catapult_mpc_target; arg[6] = catapult_mpc_settings;
    res[0] = &wanted; res[1] = next; res[2] = state->info;
    if (catapult_mpc_step(arg, res, state->iw, state->w, 0) != 0) {{ /* the QP solver gave up */
        wanted = catapult_mpc_last_plan(state, position_m);
        state->memory[0] = speed_mps;
        state->memory[2] = position_m;
        state->memory[3] = previous;
        state->failures++;
    }} else {{
        for (i = 0; i < CATAPULT_MPC_MEMORY; i++) state->memory[i] = next[i];
        if (!(state->info[0] <= CATAPULT_MPC_QP_TOLERANCE)) state->failures++;
    }}
{limits}}}
"""

#: Flags ``catapult_mpc.c`` compiles clean under.
MPC_CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: Flags ``catapult_mpc_step.c`` (CasADi's output) compiles clean under.
MPC_STEP_CFLAGS = (*MPC_CFLAGS, "-Wno-unused-parameter", "-Wno-unused-function")
#: CasADi's code-generation options of the MPC step (plain C99, caller-owned work arrays, static helpers).
MPC_CODEGEN_OPTIONS = {"with_header": True, "casadi_real": "double", "casadi_int": "long long int", "main": False,
                       "mex": False, "cpp": False, "with_mem": False, "verbose_runtime": False, "verbose": False,
                       "static_aux": True, "with_export": False}


def write_mpc_c(design: MpcDesign, folder: str | os.PathLike[str]) -> list[Path]:
    """Write the MPC law of ``design`` as C into ``folder`` (atomically; created when missing); return the files.

    ``catapult_mpc_step.c`` / ``.h`` are CasADi's C of :func:`catapult.control.mpc.mpc_step_function` (its QP
    solver ``qrqp`` with it) under the name ``catapult_mpc_step``; ``catapult_mpc.h`` / ``.c`` hold the design's
    tables as ``static const`` arrays and ``catapult_mpc_command`` (the step, the failure count, then the
    motor's slew and force clips, as :class:`~catapult.control.mpc.MpcController`). No heap: the memory and
    the work arrays are the caller's ``catapult_mpc_state``; every public symbol is prefixed ``catapult_mpc_``
    (CasADi names its helpers after the file, ``catapult_mpc_step_*``). ``catapult_mpc.c`` builds with
    :data:`MPC_CFLAGS`; CasADi's QP runtime in ``catapult_mpc_step.c`` needs ``-Wno-unused-parameter
    -Wno-unused-function`` on top (its print helpers and unused arguments), :data:`MPC_STEP_CFLAGS`.

    Parameters
    ----------
    design : MpcDesign
        The tables and settings (:func:`catapult.control.design_mpc`).
    folder : str or path-like
        Where to write.
    """
    import tempfile

    import casadi as ca

    from catapult.control.mpc import _HEAD, QP_TOLERANCE, TABLE_COLUMNS, mpc_step_function

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    s = design.settings
    step = mpc_step_function(len(design.knots_m), design.nodes, compile=False)
    named = ca.Function("catapult_mpc_step", step.mx_in(), step.call(step.mx_in(), True, False), step.name_in(),
                        step.name_out())
    with tempfile.TemporaryDirectory(prefix="catapult-mpc-") as tmp:
        generator = ca.CodeGenerator("catapult_mpc_step.c", dict(MPC_CODEGEN_OPTIONS))
        generator.add(named)
        generator.generate(str(tmp) + os.sep)
        step_c = (Path(tmp) / "catapult_mpc_step.c").read_text(encoding="utf-8")
        step_h = (Path(tmp) / "catapult_mpc_step.h").read_text(encoding="utf-8")
    memory = design.initial_memory(0.0)
    header = _MPC_HEADER.format(nodes=design.nodes, knots=len(design.knots_m), memory=len(memory),
                                period=s.period_s, latency=s.latency_s, force=s.max_force_N,
                                step=s.max_slew_Nps * s.period_s, target=design.reference.release_speed_mps,
                                tolerance=QP_TOLERANCE, sz_arg=named.sz_arg(), sz_res=named.sz_res(),
                                sz_iw=named.sz_iw(), sz_w=named.sz_w())
    source = _MPC_SOURCE.format(knots=_array(design.knots_m), width=len(TABLE_COLUMNS), table=_array(design.table),
                                target=_array([design.release_position_m, design.reference.release_speed_mps]),
                                settings_n=len(design.settings_vector), settings=_array(design.settings_vector),
                                initial=_array(memory), head=_HEAD, limits=_limits("CATAPULT_MPC"))
    guard = "#ifndef CATAPULT_MPC_STEP_H\n#define CATAPULT_MPC_STEP_H\n"
    files = {"catapult_mpc_step.h": guard + step_h.rstrip("\n") + "\n#endif\n",
             "catapult_mpc_step.c": '#include "catapult_mpc_step.h"\n' + step_c,
             "catapult_mpc.h": header, "catapult_mpc.c": source}
    paths = []
    for name, text in files.items():
        write_text_atomic(out / name, text)
        paths.append(out / name)
    return paths
