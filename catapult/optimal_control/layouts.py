"""Named layouts of the launch NLP: the phases' states and globals and the decision vector ``w``.

Built with :class:`catapult.contract.layout.Layout` from the model's state layout
:data:`catapult.contract.model.STATE`, so that :class:`~.nlp.LaunchNLP`, :mod:`~.guess` and :mod:`~.result`
find every variable by name, and the NLP parameter vector ``problem_vector`` (:data:`PROBLEM_VECTOR`).

========================== ============================================================================
layout                     entries
========================== ============================================================================
:data:`POWERED_Z`          the 12 states, ``thrust_N`` [N]
:data:`TWO_BODY_POWERED_Z` the cart's 12 states (``x_f`` ... ``R``), the UAV's 12 (``uav_x_f`` ... ``uav_R``),
                           ``thrust_N`` [N]: the powered phase on the two-body model
:data:`BRAKING_Z`          the 12 states
:data:`POWERED_GLOBALS`    ``duration_s`` (``T_p`` [s]), ``peak_accel_mps2`` (``a_peak`` [m/s^2])
:data:`BRAKING_GLOBALS`    ``duration_s`` (``T_b`` [s])
:func:`decision_layout`    ``powered`` (N stages ``X = [z, globals]``, ``U = [thrust_rate_Nps, H]``),
                           ``release`` (``X`` and ``braking_duration_s``), ``braking`` (Nb stages
                           ``X = [z, duration_s]``, ``U = [brake_force_N, H]``), ``stop`` (``X``, once)
========================== ============================================================================
"""

from __future__ import annotations

from enum import StrEnum

from catapult.contract.layout import Block, Entry, Layout
from catapult.contract.model import STATE, TWO_BODY_STATE
from catapult.contract.schema import P
from catapult.optimal_control.objectives import Objective
from catapult.simulate.options import AttachmentModel

__all__ = [
    "BRAKING_CONTROL",
    "BRAKING_GLOBALS",
    "BRAKING_Z",
    "INTEGRANDS",
    "POWERED_CONTROL",
    "POWERED_GLOBALS",
    "POWERED_Z",
    "PROBLEM_VECTOR",
    "TERMINAL",
    "TWO_BODY_POWERED_Z",
    "PhaseName",
    "decision_layout",
    "powered_z",
]


class PhaseName(StrEnum):
    """The two phases of the launch.

    Attributes
    ----------
    POWERED
        Cart and UAV attached, pushed by the motor, up to the release.
    BRAKING
        The cart alone after the release, braked to a stop.
    """

    POWERED = "powered"
    BRAKING = "braking"

#: Layout of the NLP parameter vector ``problem_vector``: the model vector ``p``, the UAV thrust, the copper-loss
#: coefficient, the largest braking force, the braking regularisation and the objective weights.
PROBLEM_VECTOR = Layout("problem_vector", [
    *P.items,
    Entry("launch.uav_thrust_N", "N", doc="UAV propeller thrust during the launch"),
    Entry("motor.copper_loss_WpN2", "W/N^2", doc="k of the resistive loss k F^2"),
    Entry("motor.max_brake_force_N", "N", doc="largest braking force (scales the braking effort)"),
    Entry("braking_regularization", "-", doc="weight of the braking regularisation"),
    *(Entry(f"weight.{o.value}", "-", doc=f"weight of the objective term {o.value}") for o in Objective),
])


#: State of the powered phase: the pair's 12 states and the motor thrust.
POWERED_Z = Layout("z", [*STATE.items, Entry("thrust_N", "N", "$F$ [N]", "linear-motor thrust")])
#: State of the powered phase on the two-body model (``two_body_ode``): the cart's 12 states under the names of
#: :data:`POWERED_Z` (so that every record reads the cart's ``x_f``, ``theta``, ... in either model), the UAV's 12
#: of :data:`catapult.contract.model.TWO_BODY_STATE` (``uav_x_f`` ... ``uav_R``, the convention of ``uav_ode``) and
#: the motor thrust.
TWO_BODY_POWERED_Z = Layout("z", [*STATE.items, *TWO_BODY_STATE.items[STATE.size:], POWERED_Z.items[-1]])
#: State of the braking phase: the cart's 12 states.
BRAKING_Z = Layout("z", STATE.items)
#: Globals of the powered phase (repeated on every stage so that each stage depends on its own variables).
POWERED_GLOBALS = Layout("globals", [Entry("duration_s", "s", "$T_p$ [s]", "duration of the powered phase"),
                               Entry("peak_accel_mps2", "m/s^2", "$a_{peak}$ [m/s$^2$]",
                                     "epigraph slack of the peak along-track acceleration")])
#: Globals of the braking phase.
BRAKING_GLOBALS = Layout("globals", [Entry("duration_s", "s", "$T_b$ [s]", "duration of the braking phase")])
#: Control of the powered phase.
POWERED_CONTROL = Layout("control", [Entry("thrust_rate_Nps", "N/s", "$dF/dt$ [N/s]", "rate of the thrust")])
#: Control of the braking phase.
BRAKING_CONTROL = Layout("control", [Entry("brake_force_N", "N", "$B$ [N]", "braking force")])
#: Integrands of the objective, the same three rows in both phases (``Phase.integrand``).
INTEGRANDS = Layout("l", [
    Entry("energy_rate_kW", "kW", "$P_{el}$ [kW]", "electrical power of the motor, F v + c F^2"),
    Entry("thrust_rate_sq", "(kN/s)^2", "$(\\dot F / 1000)^2$ [(kN/s)$^2$]", "square of the thrust rate"),
    Entry("braking_effort", "-", "$(2 B / B_{max})^2$", "braking effort of the braking regularisation"),
])
#: What the end of each phase must meet (``Phase.terminal``): speed and distance along the rails.
TERMINAL = Layout("t", [Entry("speed_mps", "m/s", "$\\dot x_m$ [m/s]", "speed along the rails"),
                        Entry("distance_m", "m", "$x_m$ [m]", "distance along the rails")])


def powered_z(model: AttachmentModel | str = AttachmentModel.RIGID) -> Layout:
    """The powered phase's state layout for the attached phase's ``model``: :data:`POWERED_Z` (``"rigid"``) or
    :data:`TWO_BODY_POWERED_Z` (``"two-body"``).

    Parameters
    ----------
    model : AttachmentModel or str
        ``"rigid"`` or ``"two-body"``.
    """
    return TWO_BODY_POWERED_Z if AttachmentModel(model) is AttachmentModel.TWO_BODY else POWERED_Z


def decision_layout(n: int, nb: int, n_helpers: int, n_helpers_braking: int, braking: bool,
                    powered: Layout = POWERED_Z) -> Layout:
    """The layout of the decision vector ``w``, stage by stage (states ``X`` then controls ``U``).

    Parameters
    ----------
    n, nb : int
        Powered and braking intervals (``nb`` is 0 without braking).
    n_helpers, n_helpers_braking : int
        Helper states per interval of the transcription (collocation states; 0 for multiple shooting).
    braking : bool
        Whether the braking phase is part of the problem (then ``release`` carries ``braking_duration_s``
        and ``stop`` is present).
    powered : Layout
        The powered phase's state ``z`` (:func:`powered_z`: :data:`POWERED_Z` by default).
    """
    powered_x = Layout("X", [Block("z", powered), *POWERED_GLOBALS.items])
    powered_u = Layout("U", [*POWERED_CONTROL.items, Block("H", powered, n_helpers)])
    braking_x = Layout("X", [Block("z", BRAKING_Z), *BRAKING_GLOBALS.items])
    braking_u = Layout("U", [*BRAKING_CONTROL.items, Block("H", BRAKING_Z, n_helpers_braking)])
    release = Layout("release", [Block("X", powered_x),
                                 Entry("braking_duration_s", "s", "$T_b$ [s]", "duration of the braking phase",
                                       size=1 if braking else 0)])
    return Layout("w", [
        Block("powered", Layout("stage", [Block("X", powered_x), Block("U", powered_u)]), n),
        Block("release", release),
        Block("braking", Layout("stage", [Block("X", braking_x), Block("U", braking_u)]), nb),
        Block("stop", braking_x, 1 if braking else 0),
    ])
