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

from catapult.model.modes import spectral_radius
from catapult.model.parameters import CatapultConfig
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.guess import guess_durations
from catapult.optimal_control.problem import LaunchProblem
from catapult.optimal_control.transcription import Integration, MultipleShooting, Transcription

__all__ = ["RK4_STEP_LIMIT", "check_rk4_steps", "fastest_modes"]

#: Largest ``h |lambda|`` accepted: RK4's stability boundary on the imaginary axis (2.83) less a margin of about a
#: tenth, for the launch's modes moving as the gaps and the speed change from the rest state's.
RK4_STEP_LIMIT = 2.5


@lru_cache(maxsize=32)
def _modes(config: CatapultConfig) -> tuple[float, float]:
    return spectral_radius(config), spectral_radius(config, alone=True)


def fastest_modes(problem: LaunchProblem) -> tuple[float, float]:
    """``max |lambda|`` of the linearised model at rest [rad/s]: the attached pair's and the cart alone's
    (:func:`catapult.model.modes.spectral_radius`).

    Parameters
    ----------
    problem : LaunchProblem
        Gives the configuration.
    """
    return _modes(problem.config)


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
