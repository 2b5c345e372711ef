"""The objective's built-in terms, their units and the default weights (:class:`~.problem.LaunchProblem`).

A user's own terms are :class:`~.constraints.ObjectiveTerm` records (:meth:`~.problem.LaunchProblem.add_objective`).
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["DEFAULT_OBJECTIVE", "OBJECTIVE_UNITS", "Objective"]


class Objective(StrEnum):
    """Terms of the objective; the unit of each is :data:`OBJECTIVE_UNITS`.

    Attributes
    ----------
    PEAK_ACCELERATION
        The epigraph slack ``a_peak >= a`` at every node and collocation point [m/s^2].
    ENERGY
        Electrical energy ``int (F v + k F^2) dt`` over the powered phase [kJ].
    JERK
        ``int (dF/dt)^2 dt`` over the powered phase [(kN/s)^2 s].
    TIME
        Time to the release ``T_p`` [s].
    POWERED_LENGTH
        Distance along the rails at the release [m].
    """

    PEAK_ACCELERATION = "peak_acceleration"
    ENERGY = "energy"
    JERK = "jerk"
    TIME = "time"
    POWERED_LENGTH = "powered_length"


#: Unit of each objective term.
OBJECTIVE_UNITS: dict[Objective, str] = {
    Objective.PEAK_ACCELERATION: "m/s^2",
    Objective.ENERGY: "kJ",
    Objective.JERK: "(kN/s)^2 s",
    Objective.TIME: "s",
    Objective.POWERED_LENGTH: "m",
}


#: The default objective: the lowest peak acceleration, with a small weight on the jerk that picks the
#: smoothest of the profiles with that peak (the peak alone leaves the thrust free wherever the acceleration
#: is below it). 1e-3 (kN/s)^2 s of jerk weigh as much as 1e-3 m/s^2 of peak.
DEFAULT_OBJECTIVE: dict[Objective, float] = {Objective.PEAK_ACCELERATION: 1.0, Objective.JERK: 1e-3}
