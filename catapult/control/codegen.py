"""The LQR launch law as C99 for the launcher's drive: the design's tables, the law, the motor's limits.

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

__all__ = ["write_lqr_c"]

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
    if (wanted < previous - CATAPULT_LQR_MAX_STEP_N) wanted = previous - CATAPULT_LQR_MAX_STEP_N;
    if (wanted > previous + CATAPULT_LQR_MAX_STEP_N) wanted = previous + CATAPULT_LQR_MAX_STEP_N;
    if (wanted < -CATAPULT_LQR_MAX_FORCE_N) wanted = -CATAPULT_LQR_MAX_FORCE_N;
    if (wanted > CATAPULT_LQR_MAX_FORCE_N) wanted = CATAPULT_LQR_MAX_FORCE_N;
    state->previous_N = wanted;
    return wanted;
}}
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
                            speed=_array(design.speed_mps), gain=_array(design.gain_Nspm))
    paths = [out / "catapult_lqr.h", out / "catapult_lqr.c"]
    write_text_atomic(paths[0], header)
    write_text_atomic(paths[1], source)
    return paths
