"""Whether the Runge-Kutta steps of a multiple-shooting transcription are stable on the levitation's modes.

The cart floats on the superconductors' field like a stiff, lightly damped spring: at rest the attached pair's
fastest mode (the pitch, about 7 Hz on the default catapult) has eigenvalues ``lambda`` of the linearised model
(``cart_ode_jac_x`` at the rest equilibrium) with ``|lambda|`` about 44 rad/s. Classical RK4 is stable on such a
mode only while ``h |lambda|`` stays below its stability boundary (about 2.83 on the imaginary axis, 2.79 on the
negative real axis): beyond it the discrete launch oscillates with a growing amplitude that the real cart does
not have, and the optimiser fits a thrust profile to that artefact (at N = 8 on the default problem it ends, after
hundreds of SQP iterations, at a peak acceleration three times the true optimum's). :func:`check_rk4_steps`
refuses such a transcription before anything is built, with the N that would be stable; collocation (A-stable
Radau and Gauss-Legendre points) and CVODES (adaptive steps) are not concerned.
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from catapult.contract.model import CART_ALONE_INPUTS, CART_INPUTS, STATE
from catapult.model.equilibrium import initial_state
from catapult.model.parameters import model_vector
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.guess import guess_durations
from catapult.optimal_control.problem import LaunchProblem
from catapult.optimal_control.transcription import Integration, MultipleShooting, Transcription
from catapult.runtime.functions import load

__all__ = ["RK4_STEP_LIMIT", "check_rk4_steps", "fastest_modes"]

#: Largest ``h |lambda|`` accepted: RK4's stability boundary on the imaginary axis (2.83) less a margin of about a
#: tenth, for the launch's modes moving as the gaps and the speed change from the rest state's.
RK4_STEP_LIMIT = 2.5


@lru_cache(maxsize=32)
def _modes(p: tuple[float, ...], rest: tuple[float, ...], uav_thrust_N: float) -> tuple[float, float]:
    """``max |lambda|`` of ``cart_ode`` and ``cart_alone_ode`` linearised at ``rest``, motor off [rad/s]."""
    out = []
    for name, u in (("cart_ode", CART_INPUTS.pack({"F_motor": 0.0, "T_uav": uav_thrust_N})),
                    ("cart_alone_ode", CART_ALONE_INPUTS.pack({"F_motor": 0.0}))):
        ode = load(name, compiled=False)  # the SX Function: differentiated here, once per configuration
        x = ca.SX.sym("x", STATE.size)
        jac = ca.Function(f"{name}_at_rest", [x], [ca.jacobian(ode(x, ca.DM(u), ca.DM(p)), x)])
        out.append(float(np.max(np.abs(np.linalg.eigvals(np.array(jac(ca.DM(rest))))))))
    return out[0], out[1]


def fastest_modes(problem: LaunchProblem) -> tuple[float, float]:
    """``max |lambda|`` of the linearised model at rest [rad/s]: the attached pair's and the cart alone's.

    Parameters
    ----------
    problem : LaunchProblem
        Gives the configuration.
    """
    c = problem.config
    return _modes(tuple(float(v) for v in model_vector(c)), tuple(float(v) for v in initial_state(c)),
                  float(c.launch.uav_thrust_N))


def check_rk4_steps(problem: LaunchProblem, transcription: Transcription) -> None:
    """Raise :class:`ProblemError` (field ``N`` or ``braking_intervals``) when an RK4 step of ``transcription``
    on ``problem`` is beyond :data:`RK4_STEP_LIMIT` on the fastest mode (see the module docstring).

    The steps are those of the cold guess (:func:`~.guess.guess_durations`): the phase's duration over its
    intervals times their steps.

    Parameters
    ----------
    problem : LaunchProblem
        The problem.
    transcription : Transcription
        Checked when it is RK4 multiple shooting.
    """
    if not isinstance(transcription, MultipleShooting) or transcription.integration is not Integration.RK4:
        return
    powered_s, braking_s = guess_durations(problem)
    pair, alone = fastest_modes(problem)
    phases = [("N", "powered", powered_s, transcription.N, transcription.steps, pair)]
    if problem.braking:
        phases.append(("braking_intervals", "braking", braking_s, transcription.braking_intervals,
                       transcription.braking_steps, alone))
    for field, phase, duration, intervals, steps, lam in phases:
        h = duration / (intervals * steps)
        if h * lam > RK4_STEP_LIMIT:
            needed = math.ceil(duration * lam / (RK4_STEP_LIMIT * steps))
            raise ProblemError(
                f"{field} = {intervals}: an RK4 step of the {phase} phase is {h:.3g} s ({duration:.3g} s over "
                f"{intervals} intervals of {steps} step{'s' if steps > 1 else ''}), and its product with the fastest "
                f"levitation mode ({lam:.3g} rad/s, {lam / (2 * math.pi):.2g} Hz) is {h * lam:.2f}, beyond "
                f"{RK4_STEP_LIMIT} (RK4's stability limit with a margin): use {field} >= {needed}, more steps per "
                "interval, or collocation (radau)", field=field)
