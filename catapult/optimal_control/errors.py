"""Errors of the launch optimisation: bad input, a target no motor can reach, a solver that gives up."""

from __future__ import annotations

from typing import Any

from catapult.errors import CatapultError, CatapultInputError

__all__ = ["InfeasibleTarget", "OptimalControlError", "ProblemError", "SolverFailed"]


class OptimalControlError(CatapultError):
    """Base class of the errors of :mod:`catapult.optimal_control` (exit 1 unless a subclass says otherwise)."""


class ProblemError(OptimalControlError, CatapultInputError):
    """A badly declared problem or option (exit 2); ``field`` names it, the message gives the value and what was
    expected."""


class InfeasibleTarget(OptimalControlError):
    """The target release speed is above what the motor can reach at all (checked before solving).

    Attributes
    ----------
    target_speed_mps : float
        The requested release speed [m/s].
    bound_mps : float
        The upper bound [m/s]: :func:`catapult.optimal_control.reachable_speed_bound`, or with the braking phase
        :func:`catapult.optimal_control.stoppable_speed_bound`.
    powered_length_m : float
        The powered length the bound is for [m].
    source : str
        Where the target came from: the configuration key (default) or the command-line flag.
    braking : bool
        Whether the bound includes the braking phase (the cart stopped by the brake in the track left).
    """

    def __init__(self, target_speed_mps: float, bound_mps: float, powered_length_m: float, *,
                 source: str = "launch.release_speed_mps", braking: bool = False) -> None:
        stop = (", then stopped by motor.max_brake_force_N within the track left" if braking else "")
        super().__init__(
            f"{source} = {target_speed_mps:.6g} m/s is above the reachable release speed {bound_mps:.6g} m/s "
            f"(motor.max_force_N and motor.max_power_W over track.powered_length_m = {powered_length_m:.6g} m{stop}, "
            f"without losses): lower {source} or raise the motor's limits or the track's lengths"
        )
        self.target_speed_mps = float(target_speed_mps)
        self.bound_mps = float(bound_mps)
        self.powered_length_m = float(powered_length_m)
        self.source = source
        self.braking = bool(braking)

    def from_source(self, source: str) -> InfeasibleTarget:
        """The same error, its message naming ``source`` as where the target came from.

        Parameters
        ----------
        source : str
            A command-line flag such as ``--target-speed``.
        """
        return InfeasibleTarget(self.target_speed_mps, self.bound_mps, self.powered_length_m, source=source,
                                braking=self.braking)

    def details(self) -> dict[str, Any]:
        return {"target_speed_mps": self.target_speed_mps, "bound_mps": self.bound_mps}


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

    def details(self) -> dict[str, Any]:
        return {"status": self.status}
