"""Errors of the launch simulation: what the solver says no to, and what is rejected before integrating."""

from __future__ import annotations

from catapult.errors import CatapultError, CatapultInputError

__all__ = ["InputRejected", "SimulationError"]


class SimulationError(CatapultError, RuntimeError):
    """The integrator failed, or the state stopped being finite (exit 1).

    The message says where: the phase, the time interval [s] and, for a non-finite state, which states;
    for an integrator failure, the solver's own status (for example ``CV_TOO_MUCH_WORK``).

    Attributes
    ----------
    phase : str or None
        The phase of the launch (``"attached"``, ``"cart"`` or ``"uav"``).
    time_s : float or None
        Start of the step that failed [s].
    status : str or None
        The solver's status, when it gave one.
    states : tuple of str
        Names of the non-finite states, if any.
    """

    def __init__(self, message: str, *, phase: str | None = None, time_s: float | None = None,
                 status: str | None = None, states: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.phase = phase
        self.time_s = time_s
        self.status = status
        self.states = states


class InputRejected(CatapultInputError):
    """A configuration or profile rejected before integrating (it cannot levitate, brake, ...; exit 2).

    The message gives the numbers and names the fields; ``field`` is the main one (``group.key``).
    """
