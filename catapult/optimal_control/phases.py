"""The two phases of the launch as CasADi functions of state, control, phase globals and ``problem_vector``.

Each :class:`Phase` is what a transcription needs and nothing more: the right-hand side, the path
constraints (evaluated at every node and collocation point), the integrands of the objective and the
terminal quantities. Shapes (``problem_vector`` is the NLP parameter vector, :data:`~.problem.PROBLEM_VECTOR`):

========== ===================================== ==================== ================== ==============
phase      state ``z``                           control ``control``        globals ``phase_globals``      model
========== ===================================== ==================== ================== ==============
powered    ``x`` (12) and thrust ``F`` [N] (13)  ``dF/dt`` [N/s] (1)  ``T_p``, ``a_peak`` ``cart_ode``
braking    ``x`` (12)                            brake ``B`` [N] (1)  ``T_b``            ``cart_alone_ode``
========== ===================================== ==================== ================== ==============

``x = [x_f, y_f, z_f, phi, theta, psi, U, V, W, P, Q, R]`` (``STATE``). The first global is the phase
duration [s]; ``a_peak`` [m/s^2] is the epigraph slack of the peak acceleration.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca

from catapult.contract.layout import Layout
from catapult.contract.model import OUTPUTS
from catapult.model.parameters import P_NAMES
from catapult.optimal_control.layouts import (
    BRAKING_CONTROL,
    BRAKING_GLOBALS,
    BRAKING_Z,
    INTEGRANDS,
    POWERED_CONTROL,
    POWERED_GLOBALS,
    POWERED_Z,
    TERMINAL,
    PhaseName,
)
from catapult.optimal_control.problem import PROBLEM_VECTOR, ConstraintKind
from catapult.runtime.functions import load

__all__ = ["Phase", "braking_phase", "powered_phase"]

_P = PROBLEM_VECTOR.span(P_NAMES[0], P_NAMES[-1])
_Q_UAV_THRUST = PROBLEM_VECTOR.index("launch.uav_thrust_N")
_Q_COPPER = PROBLEM_VECTOR.index("motor.copper_loss_WpN2")
_Q_BRAKE = PROBLEM_VECTOR.index("motor.max_brake_force_N")
_STATES, _F = POWERED_Z.span("x_f", "R"), POWERED_Z.index("thrust_N")
_PEAK = POWERED_GLOBALS.index("peak_accel_mps2")
_HOOK_FORCE = OUTPUTS["attachment_wrench"].span("X", "Z")


def _stack(layout: Layout, **rows: ca.SX | float) -> ca.SX:
    """The column of ``rows`` (one scalar per name of ``layout``) in the layout's order."""
    if set(rows) != set(layout.names):
        raise ValueError(f"layout {layout.name!r}: rows {sorted(rows)}, expected {list(layout.names)}")
    return ca.vertcat(*(rows[name] for name in layout.names))


def _named(outputs: dict[str, ca.SX], name: str) -> dict[str, ca.SX]:
    """The entries of the exported output ``name`` by their names (:data:`catapult.contract.model.OUTPUTS`)."""
    return OUTPUTS[name].unpack(outputs[name])


@dataclass(frozen=True)
class Phase:
    """One phase of the launch.

    Attributes
    ----------
    name : PhaseName
        :attr:`PhaseName.POWERED` or :attr:`PhaseName.BRAKING`.
    states, controls, globals : tuple of str
        Names (and so sizes) of ``z``, ``control`` and ``phase_globals``; ``globals[0]`` is the duration.
    rhs : casadi.Function
        ``(z, control, problem_vector) -> dz/dt``.
    path : casadi.Function
        ``(z, phase_globals, problem_vector) -> c``, one row per entry of ``path_kinds``: the path constraints of
        every node and collocation point.
    path_kinds : tuple of ConstraintKind
        What each row of ``path`` is.
    node_path : casadi.Function
        ``(z, phase_globals, problem_vector) -> c``, one row per entry of ``node_kinds``: the constraints of the
        nodes only (the peak-acceleration epigraph).
    node_kinds : tuple of ConstraintKind
        What each row of ``node_path`` is.
    integrand : casadi.Function
        ``(z, control, problem_vector) -> [energy rate [kW], (dF/dt / 1000)^2 [(kN/s)^2], (2 B / B_max)^2 [-]]``,
        the last the braking effort of the braking regularisation
        (:attr:`~.problem.LaunchProblem.braking_regularization`, ``B_max = motor.max_brake_force_N``).
    terminal : casadi.Function
        ``(z, problem_vector) -> [speed along the rails [m/s], distance along the rails [m]]`` at the end of the phase.
    terminal_kinds : tuple of ConstraintKind
        What the two rows of ``terminal`` are.
    report : casadi.Function
        ``(z, control, problem_vector) -> named outputs`` for results and plots: ``track`` (4), ``gaps`` (4),
        ``accel`` (along-track acceleration of the pole [m/s^2]), ``uav_accel`` (along ``x_c`` [m/s^2]),
        ``hook_force`` (norm [N]), ``power`` (``F v`` [W]).
    """

    name: PhaseName
    states: tuple[str, ...]
    controls: tuple[str, ...]
    globals: tuple[str, ...]
    rhs: ca.Function
    path: ca.Function
    path_kinds: tuple[ConstraintKind, ...]
    node_path: ca.Function
    node_kinds: tuple[ConstraintKind, ...]
    integrand: ca.Function
    terminal: ca.Function
    terminal_kinds: tuple[ConstraintKind, ...]
    report: ca.Function

    @property
    def nz(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def nw(self) -> int:
        """Number of controls."""
        return len(self.controls)

    @property
    def ng(self) -> int:
        """Number of globals."""
        return len(self.globals)


_GAPS = (ConstraintKind.GAP,) * 4
_REPORT = ["track", "gaps", "accel", "uav_accel", "hook_force", "power"]


@cache
def powered_phase() -> Phase:
    """The cart with the UAV attached, pushed by the motor (``cart_ode``, ``cart_outputs``)."""
    ode, out = load("cart_ode", compiled=False), load("cart_outputs", compiled=False)
    z, control, phase_globals, problem_vector = (
        POWERED_Z.casadi_sym(ca.SX),
        POWERED_CONTROL.casadi_sym(ca.SX),
        POWERED_GLOBALS.casadi_sym(ca.SX),
        PROBLEM_VECTOR.casadi_sym(ca.SX),
    )
    x, thrust, p = z[_STATES], z[_F], problem_vector[_P]
    thrust_rate = POWERED_CONTROL.unpack(control)["thrust_rate_Nps"]
    u = ca.vertcat(thrust, problem_vector[_Q_UAV_THRUST])
    xdot = ode(x, u, p)
    o = out.call({"x": x, "u": u, "p": p})
    track = o["track"]
    along = _named(o, "track")
    speed, distance = along["xdot_m"], along["x_m"]
    accel = ca.jtimes(speed, x, xdot)  # along-track acceleration of the pole, d/dt of xdot_m
    uav_accel = _named(o, "uav_accel")["x"]
    hook = o["attachment_wrench"][_HOOK_FORCE]
    path = ca.vertcat(o["gaps"], uav_accel, ca.sumsqr(hook), thrust * speed, accel - phase_globals[_PEAK])
    energy_rate = (thrust * speed + problem_vector[_Q_COPPER] * thrust**2) / 1e3
    integrand = _stack(
        INTEGRANDS, energy_rate_kW=energy_rate, thrust_rate_sq=(thrust_rate / 1e3) ** 2, braking_effort=0
    )
    return Phase(
        name=PhaseName.POWERED,
        states=POWERED_Z.names,
        controls=POWERED_CONTROL.names,
        globals=POWERED_GLOBALS.names,
        rhs=ca.Function(
            "powered_rhs",
            [z, control, problem_vector],
            [ca.vertcat(xdot, control)],
            ["z", "control", "problem_vector"],
            ["zdot"],
        ),
        path=ca.Function(
            "powered_path",
            [z, phase_globals, problem_vector],
            [ca.cse(path)],
            ["z", "phase_globals", "problem_vector"],
            ["c"],
        ),
        path_kinds=(
            *_GAPS,
            ConstraintKind.UAV_ACCEL,
            ConstraintKind.HOOK_FORCE,
            ConstraintKind.POWER,
            ConstraintKind.PEAK_ACCEL,
        ),
        node_path=ca.Function(
            "powered_node_path",
            [z, phase_globals, problem_vector],
            [ca.SX(0, 1)],
            ["z", "phase_globals", "problem_vector"],
            ["c"],
        ),
        node_kinds=(),
        integrand=ca.Function(
            "powered_integrand", [z, control, problem_vector], [integrand], ["z", "control", "problem_vector"], ["l"]
        ),
        terminal=ca.Function(
            "release",
            [z, problem_vector],
            [_stack(TERMINAL, speed_mps=speed, distance_m=distance)],
            ["z", "problem_vector"],
            ["t"],
        ),
        terminal_kinds=(ConstraintKind.RELEASE_SPEED, ConstraintKind.RELEASE_POSITION),
        report=ca.Function(
            "powered_report",
            [z, control, problem_vector],
            [track, o["gaps"], accel, uav_accel, ca.norm_2(hook), thrust * speed],
            ["z", "control", "problem_vector"],
            _REPORT,
        ),
    )


@cache
def braking_phase() -> Phase:
    """The cart alone after the release, braked (``cart_alone_ode``, ``cart_alone_outputs``)."""
    ode, out = load("cart_alone_ode", compiled=False), load("cart_alone_outputs", compiled=False)
    z, control, phase_globals, problem_vector = (
        BRAKING_Z.casadi_sym(ca.SX),
        BRAKING_CONTROL.casadi_sym(ca.SX),
        BRAKING_GLOBALS.casadi_sym(ca.SX),
        PROBLEM_VECTOR.casadi_sym(ca.SX),
    )
    p = problem_vector[_P]
    brake = BRAKING_CONTROL.unpack(control)["brake_force_N"]
    u = -brake
    o = out.call({"x": z, "u": u, "p": p})
    xdot = ode(z, u, p)
    track = o["track"]
    along = _named(o, "track")
    speed, distance = along["xdot_m"], along["x_m"]
    integrand = _stack(
        INTEGRANDS, energy_rate_kW=0, thrust_rate_sq=0, braking_effort=(2 * brake / problem_vector[_Q_BRAKE]) ** 2
    )
    return Phase(
        name=PhaseName.BRAKING,
        states=BRAKING_Z.names,
        controls=BRAKING_CONTROL.names,
        globals=BRAKING_GLOBALS.names,
        rhs=ca.Function(
            "braking_rhs", [z, control, problem_vector], [xdot], ["z", "control", "problem_vector"], ["zdot"]
        ),
        path=ca.Function(
            "braking_path",
            [z, phase_globals, problem_vector],
            [o["gaps"]],
            ["z", "phase_globals", "problem_vector"],
            ["c"],
        ),
        path_kinds=_GAPS,
        node_path=ca.Function(
            "braking_node_path",
            [z, phase_globals, problem_vector],
            [ca.SX(0, 1)],
            ["z", "phase_globals", "problem_vector"],
            ["c"],
        ),
        node_kinds=(),
        integrand=ca.Function(
            "braking_integrand", [z, control, problem_vector], [integrand], ["z", "control", "problem_vector"], ["l"]
        ),
        terminal=ca.Function(
            "stop",
            [z, problem_vector],
            [_stack(TERMINAL, speed_mps=speed, distance_m=distance)],
            ["z", "problem_vector"],
            ["t"],
        ),
        terminal_kinds=(ConstraintKind.STOP_SPEED, ConstraintKind.STOP_POSITION),
        report=ca.Function(
            "braking_report",
            [z, control, problem_vector],
            [track, o["gaps"], ca.jtimes(speed, z, xdot), 0, 0, -brake * speed],
            ["z", "control", "problem_vector"],
            _REPORT,
        ),
    )
