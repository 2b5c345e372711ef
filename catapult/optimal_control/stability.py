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

On the two-body model (:attr:`~.problem.LaunchProblem.model`) the powered phase's fastest mode is the hook's
(about 524 rad/s on the default catapult, :func:`catapult.model.modes.spectral_radius` with ``two_body``): an RK4
step must then be below 4.8 ms, :func:`stable_steps` the sub-steps per interval that keep it so.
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
from catapult.simulate.options import AttachmentModel

__all__ = ["RK4_STEP_LIMIT", "check_rk4_steps", "fastest_modes", "stable_steps"]

#: Largest ``h |lambda|`` accepted: RK4's stability boundary on the imaginary axis (2.83) less a margin of about a
#: tenth, for the launch's modes moving as the gaps and the speed change from the rest state's.
RK4_STEP_LIMIT = 2.5


@lru_cache(maxsize=32)
def _modes(config: CatapultConfig, two_body: bool = False) -> tuple[float, float]:
    return spectral_radius(config, two_body=two_body), spectral_radius(config, alone=True)


def fastest_modes(problem: LaunchProblem) -> tuple[float, float]:
    """``max |lambda|`` of the linearised model at rest [rad/s]: the attached pair's (of the problem's
    :attr:`~.problem.LaunchProblem.model`: on the two-body model the hook's) and the cart alone's
    (:func:`catapult.model.modes.spectral_radius`).

    Parameters
    ----------
    problem : LaunchProblem
        Gives the configuration and the model.
    """
    return _modes(problem.config, problem.model is AttachmentModel.TWO_BODY)


def stable_steps(problem: LaunchProblem, N: int) -> int:
    """The fewest RK4 steps per powered interval that keep ``h |lambda|`` within :data:`RK4_STEP_LIMIT` on the
    powered phase's fastest mode with ``N`` intervals over the cold guess's duration (1 on the rigid default).

    Parameters
    ----------
    problem : LaunchProblem
        The problem (its model and configuration).
    N : int
        Powered intervals.
    """
    duration = guess_durations(problem)[0]
    return max(1, math.ceil(duration * fastest_modes(problem)[0] / (RK4_STEP_LIMIT * N)))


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
            per_interval = math.ceil(duration * lam / (RK4_STEP_LIMIT * intervals))
            mode = ("mode (the hook's, two-body model)" if field == "N" and problem.model is AttachmentModel.TWO_BODY
                    else "levitation mode")
            raise ProblemError(
                f"{field} = {intervals}: an RK4 step of the {phase} phase is {h:.3g} s ({duration:.3g} s over "
                f"{intervals} intervals of {steps} step{'s' if steps > 1 else ''}), and its product with the fastest "
                f"{mode} ({lam:.3g} rad/s, {lam / (2 * math.pi):.2g} Hz) is {h * lam:.2f}, beyond "
                f"{RK4_STEP_LIMIT} (RK4's stability limit with a margin): use {field} >= {needed}, "
                f"{per_interval} steps per interval, or collocation (radau)", field=field)
