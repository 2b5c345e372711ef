"""Errors of the launch optimisation: bad input, a target no motor can reach, a solver that gives up."""

from __future__ import annotations

from typing import Any

__all__ = ["InfeasibleTarget", "OptimalControlError", "ProblemError", "SolverFailed"]


class OptimalControlError(Exception):
    """Base class of the errors of :mod:`catapult.optimal_control`."""


class ProblemError(OptimalControlError, ValueError):
    """A badly declared problem or option; ``field`` names it, the message gives the value and what was expected."""

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class InfeasibleTarget(OptimalControlError):
    """The target release speed is above what the motor can reach at all (checked before solving).

    Attributes
    ----------
    target_speed_mps : float
        The requested release speed [m/s].
    bound_mps : float
        The upper bound of :func:`catapult.optimal_control.reachable_speed_bound` [m/s].
    powered_length_m : float
        The powered length the bound is for [m].
    """

    def __init__(self, target_speed_mps: float, bound_mps: float, powered_length_m: float) -> None:
        super().__init__(
            f"target release speed {target_speed_mps:.6g} m/s is above the reachable bound {bound_mps:.6g} m/s "
            f"(motor.max_force_N and motor.max_power_W over track.powered_length_m = {powered_length_m:.6g} m, "
            "without losses): lower launch.release_speed_mps or raise the motor's limits or the powered length"
        )
        self.target_speed_mps = float(target_speed_mps)
        self.bound_mps = float(bound_mps)
        self.powered_length_m = float(powered_length_m)


class SolverFailed(OptimalControlError):
    """The NLP solver did not converge.

    Attributes
    ----------
    status : str
        The solver's return status (for example ``"Infeasible_Problem_Detected"``).
    iterate : OptimalLaunch
        The solver's last iterate, unpacked like a solution, for inspection (its ``success`` is False).
    """

    def __init__(self, status: str, iterate: Any, hint: str = "") -> None:
        message = f"the NLP solver failed: {status}"
        if hint:
            message += f" ({hint})"
        super().__init__(message)
        self.status = status
        self.iterate = iterate
