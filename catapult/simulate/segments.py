"""The segments of a launch: one body, one motor law, its event functions and its output channels.

A launch (paper section 8) is a sequence of segments, each integrated by one
:class:`~catapult.simulate.integrators.TimeScaledIntegrator`:

=================  =================  ==============  ====================================================
segment            body (function)    motor           events
=================  =================  ==============  ====================================================
``PAIR_POWERED``   cart + UAV         launch profile  rail contact, release, end of powered section
                   (``cart_ode``)
``PAIR_BRAKING``   cart + UAV         brake           rail contact, release, stop, overrun
``TWO_BODY_*``     cart and UAV on    as ``PAIR_*``   as ``PAIR_*``
                   the hook
                   (``two_body_ode``)
``CART_COASTING``  cart alone         none            rail contact, end of powered section
                   (``cart_alone_ode``)
``CART_BRAKING``   cart alone         brake           rail contact, stop, overrun
``UAV_FLIGHT``     UAV (``uav_ode``,  --              UAV down to ``z_f = 0``
                   ``uav_pitch_hold``)
=================  =================  ==============  ====================================================

Everything is a CasADi expression of time ``t`` [s], the state ``x`` (12, ``STATE`` order) and the launch
vector ``launch_vector`` (:data:`catapult.simulate.thrust.LAUNCH_VECTOR`), built from the exported functions
only: the distance and speed along the rails are ``x_m`` and ``u_m`` of the output ``track``, the velocity of a
point in ``f`` is the time derivative of its position output. Segment models are cached by their
(hashable) description, so repeated launches reuse the integrators.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from functools import cache, cached_property

import casadi as ca
import numpy as np

from catapult.contract.layout import Layout
from catapult.contract.model import CART_INPUTS, CONTAINERS, OUTPUTS, PITCH_LIMIT_RAD, STATE, TWO_BODY_STATE
from catapult.model.parameters import P_NAMES, ReleaseMode
from catapult.model.rail import model_parameters
from catapult.runtime.functions import load
from catapult.simulate.events import Direction, EventKind, EventSpec
from catapult.simulate.integrators import JIT_OPTIONS, BlockCall, IntegratorSettings, PointCall, TimeScaledIntegrator
from catapult.simulate.thrust import (
    LAUNCH_VECTOR,
    BrakeSpec,
    ConstantAcceleration,
    HeldThrust,
    MotorLaw,
    MotorProfile,
    TableSpec,
    affine_dynamics,
    launch_index,
    motor_thrust,
    uav_thrust,
)

__all__ = ["HELD_RK4_STEPS", "Body", "SegmentKind", "SegmentModel", "segment_model"]

#: Classical Runge-Kutta steps of one call of a held-thrust segment's ``held_step`` (one interval of constant
#: command, at most one controller sample: 0.25 ms steps at 1 kHz, where the fastest levitation mode, about
#: 35 rad/s, has ``omega h`` below 0.01 and the method's local error ``(omega h)^5 / 120`` is below 1e-12).
HELD_RK4_STEPS = 4

_CONTAINER_TAGS = tuple(c.tag for c in CONTAINERS)
_POSITION, _Z, _THETA = STATE.span("x_f", "z_f"), STATE.index("z_f"), STATE.index("theta")
_TRACK = OUTPUTS["track"]
_P = LAUNCH_VECTOR.span(P_NAMES[0], P_NAMES[-1])
_GAPS = tuple(f"gap_{tag}_m" for tag in _CONTAINER_TAGS)
#: Channels recorded at every sample during the integration, by body (with the event functions): the gaps
#: the summary reads. The other channels it reads are in _DERIVED.
_MONITORED: dict[str, tuple[str, ...]] = {"PAIR": _GAPS, "TWO_BODY": _GAPS, "CART": _GAPS, "UAV": ()}
#: Channels the launch summary reads besides the gaps, evaluated over a run's samples when first asked for
#: (:meth:`~catapult.simulate.engine.SegmentRun.monitored`), not at every output step of the integration: the
#: thrust and the accelerations need the whole model, a large part of a launch's cost if evaluated at every step.
_DERIVED: dict[str, tuple[str, ...]] = {
    "PAIR": ("thrust_N", "accel_track_mps2", "uav_accel_x_mps2", "hook_force_N"),
    "TWO_BODY": ("thrust_N", "accel_track_mps2", "uav_accel_x_mps2", "hook_force_N", "hook_force_excess_N",
                 "hook_deflection_m", "hook_rotation_rad", "hook_energy_J", "hook_relative_speed_mps"),
    "CART": (), "UAV": ()}
#: The UAV's part of the two-body state, and its velocities and angular velocities.
_UAV_STATE = slice(STATE.size, TWO_BODY_STATE.size)
_VELOCITY, _OMEGA = STATE.span("U", "W"), STATE.span("P", "R")
_AXES = ("x", "y", "z")


class Body(Enum):
    """Which rigid body a segment integrates, and with which exported functions."""

    PAIR = ("cart_ode", "cart_outputs")
    TWO_BODY = ("two_body_ode", "two_body_outputs")
    CART = ("cart_alone_ode", "cart_alone_outputs")
    UAV = ("uav_ode", "uav_outputs")

    @property
    def attached(self) -> bool:
        """True for the cart carrying the UAV (one rigid body, or two on the hook)."""
        return self in (Body.PAIR, Body.TWO_BODY)

    @property
    def state(self) -> Layout:
        """The layout of the body's state."""
        return TWO_BODY_STATE if self is Body.TWO_BODY else STATE


class SegmentKind(Enum):
    """A segment of the launch: phase name, body and motor law (see the module docstring)."""

    PAIR_POWERED = ("attached", Body.PAIR, MotorLaw.PROFILE)
    PAIR_BRAKING = ("attached", Body.PAIR, MotorLaw.BRAKE)
    TWO_BODY_POWERED = ("attached", Body.TWO_BODY, MotorLaw.PROFILE)
    TWO_BODY_BRAKING = ("attached", Body.TWO_BODY, MotorLaw.BRAKE)
    CART_COASTING = ("cart", Body.CART, MotorLaw.COAST)
    CART_BRAKING = ("cart", Body.CART, MotorLaw.BRAKE)
    UAV_FLIGHT = ("uav", Body.UAV, None)

    @property
    def phase(self) -> str:
        """``"attached"``, ``"cart"`` or ``"uav"``: the time series the segment belongs to."""
        return self.value[0]

    @property
    def body(self) -> Body:
        return self.value[1]

    @property
    def law(self) -> MotorLaw | None:
        return self.value[2]


@dataclass(frozen=True, eq=False)
class SegmentModel:
    """Compiled functions and integrator of one segment.

    Attributes
    ----------
    kind : SegmentKind
        The segment.
    integrator : TimeScaledIntegrator
        ``dx/dt = f(t, x, launch_vector)`` over any step, with ``monitor`` evaluated at every output step.
    events : tuple of EventSpec
        The event functions: the first ``len(events)`` outputs of ``monitor``.
    monitor : casadi.Function
        ``(t, x, launch_vector) -> m``: the event functions, then the gaps of the cart (named in ``monitor_names``),
        recorded at every sample during the integration.
    monitor_names : tuple of str
        Names of the outputs of ``monitor`` (event labels, then channel names).
    derived_names : tuple of str
        The other channels the summary reads (the thrust, the along-track and the UAV's accelerations of the
        attached pair; none for the cart alone and the UAV), evaluated over a run's samples on request
        (``derived_block``).
    channels_block, derived_block : casadi.Function
        ``channels``, and the channels of ``derived_names``, at a block of points in one call (a serial map over
        ``chunk_steps`` points, compiled with the rest): the tables over a run's samples.
    held_step : casadi.Function or None
        Segments driven by :class:`~catapult.simulate.thrust.HeldThrust` only: ``(t, x, launch_vector, h) ->
        [x(t + h); monitor(t + h)]``, :data:`HELD_RK4_STEPS` classical Runge-Kutta steps over ``h`` with the
        held command, compiled with the rest (one call per interval of constant command of a closed loop,
        :mod:`catapult.simulate.closed_loop`).
    event_rates : casadi.Function
        ``(t, x, launch_vector) -> [dg/dt; d2g/dt2]`` of the event functions along the trajectory: the first derivatives
        (for the cubic Hermite guess of a crossing), then the second (with them, the length of the next
        integrator call, :func:`~catapult.simulate.events.predicted_crossing`).
    rhs : casadi.Function
        ``(t, x, launch_vector) -> xdot``.
    channels : casadi.Function
        ``(t, x, launch_vector) -> values`` of every output channel named in ``channel_names`` (units in the names).
    channel_names : tuple of str
        Names of the outputs of ``channels``, in order.
    """

    kind: SegmentKind
    integrator: TimeScaledIntegrator
    events: tuple[EventSpec, ...]
    monitor: ca.Function
    monitor_names: tuple[str, ...]
    derived_names: tuple[str, ...]
    event_rates: ca.Function
    rhs: ca.Function
    channels: ca.Function
    channel_names: tuple[str, ...]
    channels_block: ca.Function
    derived_block: ca.Function
    held_step: ca.Function | None = None

    def monitor_at(self, t: float, x: np.ndarray, launch_vector: np.ndarray | ca.DM) -> np.ndarray:
        """Monitor values (events first) at one point.

        Parameters
        ----------
        t : float
            Time [s].
        x : numpy.ndarray
            State.
        launch_vector : numpy.ndarray or casadi.DM
            The launch vector.
        """
        return self._point_calls[0](t, x, launch_vector)

    def event_rates_at(self, t: float, x: np.ndarray, launch_vector: np.ndarray | ca.DM) -> np.ndarray:
        """``event_rates`` at one point: ``dg/dt`` of every event function, then ``d2g/dt2``.

        Parameters
        ----------
        t, x, launch_vector : float, numpy.ndarray, numpy.ndarray or casadi.DM
            Time [s], state and launch vector, as for :meth:`monitor_at`.
        """
        return self._point_calls[1](t, x, launch_vector)

    @cached_property
    def _point_calls(self) -> tuple[PointCall, PointCall, PointCall]:
        return PointCall(self.monitor), PointCall(self.event_rates), PointCall(self.channels)

    def channel_table(self, times: np.ndarray, states: np.ndarray, launch_vector: np.ndarray | ca.DM) -> np.ndarray:
        """Output channels at every point, shape ``(len(times), len(channel_names))``.

        Parameters
        ----------
        times : numpy.ndarray
            Times [s].
        states : numpy.ndarray
            States, one row per time.
        launch_vector : numpy.ndarray or casadi.DM
            The launch vector.
        """
        if len(times) == 0:
            return np.zeros((0, len(self.channel_names)))
        if len(times) == 1:
            return self._point_calls[2](float(times[0]), np.asarray(states, dtype=float)[0], launch_vector)[None, :]
        return self._block_calls[0](times, states, launch_vector)

    def derived_table(self, times: np.ndarray, states: np.ndarray, launch_vector: np.ndarray | ca.DM) -> np.ndarray:
        """The channels of ``derived_names`` at every point, shape ``(len(times), len(derived_names))``.

        Parameters
        ----------
        times, states, launch_vector : numpy.ndarray, numpy.ndarray, numpy.ndarray or casadi.DM
            As for :meth:`channel_table`.
        """
        if len(times) == 0 or not self.derived_names:
            return np.zeros((len(times), len(self.derived_names)))
        return self._block_calls[1](times, states, launch_vector)

    @cached_property
    def _block_calls(self) -> tuple[BlockCall, BlockCall]:
        return BlockCall(self.channels_block), BlockCall(self.derived_block)


@dataclass(frozen=True)
class _Expressions:
    """Symbolic pieces of a segment before they become Functions."""

    rhs: ca.SX
    events: list[tuple[EventSpec, ca.SX]]
    channels: list[tuple[str, ca.SX]]


def _named(prefix: str, suffix: str, values: ca.SX, tags: tuple[str, ...]) -> list[tuple[str, ca.SX]]:
    return [(f"{prefix}{tag}{suffix}", values[i]) for i, tag in enumerate(tags)]


def _output(out: dict[str, ca.SX], name: str) -> dict[str, ca.SX]:
    """The entries of the exported output ``name`` by their names (:data:`catapult.contract.model.OUTPUTS`)."""
    return OUTPUTS[name].unpack(out[name])


def _track_channels(track: ca.SX, xdot: ca.SX, x: ca.SX) -> list[tuple[str, ca.SX]]:
    along = _TRACK.unpack(track)
    return [
        ("x_track_m", along["x_m"]),
        ("v_track_mps", along["xdot_m"]),
        ("z_track_m", along["z_m"]),
        ("zdot_track_mps", along["zdot_m"]),
        *_motion_channels(x, xdot),
    ]


def _motion_channels(x: ca.SX, xdot: ca.SX) -> list[tuple[str, ca.SX]]:
    """Height and velocity of a body's pole in frame f (z down, so height = -z_f)."""
    velocity = xdot[_POSITION]
    rates = STATE.unpack(xdot)
    return [
        ("height_m", -x[_Z]),
        ("vx_f_mps", rates["x_f"]),
        ("vy_f_mps", rates["y_f"]),
        ("vz_f_mps", rates["z_f"]),
        ("climb_rate_mps", -rates["z_f"]),
        ("speed_mps", ca.norm_2(velocity)),
    ]


def _container_channels(out: dict[str, ca.SX]) -> list[tuple[str, ca.SX]]:
    return [
        *_named("gap_", "_m", out["gaps"], _CONTAINER_TAGS),
        *_named("gap_rate_", "_mps", out["gap_rates"], _CONTAINER_TAGS),
        *_named("lateral_offset_", "_m", out["lateral_offsets"], _CONTAINER_TAGS),
        *_named("levitation_force_", "_N", out["levitation_forces"], _CONTAINER_TAGS),
    ]


def _cart_events(kind: SegmentKind, release: ReleaseMode, out: dict[str, ca.SX], launch_vector: ca.SX
                 ) -> list[tuple[EventSpec, ca.SX]]:
    """Rail contact of each container, release, section ends, and the stop in the braking section."""
    along = _output(out, "track")
    position, speed = along["x_m"], along["xdot_m"]
    powered = launch_vector[launch_index("track.powered_length_m")]
    end = powered + launch_vector[launch_index("track.braking_length_m")]
    events = [(EventSpec(EventKind.RAIL_CONTACT, Direction.FALLING, i), gap)
              for i, gap in enumerate(_output(out, "gaps").values())]
    events.append((EventSpec(EventKind.TRACK_START, Direction.FALLING),
                   position + launch_vector[launch_index("cart.container_x_m")]))
    if kind.body.attached:
        if release is ReleaseMode.SPEED:
            events.append(
                (
                    EventSpec(EventKind.RELEASE, Direction.RISING),
                    speed - launch_vector[launch_index("launch.release_speed_mps")],
                )
            )
        elif release is ReleaseMode.HOOK_FORCE:
            events.append(
                (
                    EventSpec(EventKind.RELEASE, Direction.FALLING),
                    _output(out, _hook_output(kind.body))["X"]
                    - launch_vector[launch_index("launch.release_hook_force_N")],
                )
            )
        elif kind.law is MotorLaw.PROFILE:  # END_OF_POWERED
            events.append((EventSpec(EventKind.RELEASE, Direction.RISING), position - powered))
    if kind.law is not MotorLaw.BRAKE and not (
        kind.body.attached and kind.law is MotorLaw.PROFILE and release is ReleaseMode.END_OF_POWERED
    ):
        events.append((EventSpec(EventKind.POWERED_END, Direction.RISING), position - powered))
    if kind.law is MotorLaw.BRAKE:
        events.append((EventSpec(EventKind.CART_STOPPED, Direction.FALLING), speed))
        events.append((EventSpec(EventKind.OVERRUN, Direction.RISING), position - end))
    return events


def _force(wrench: dict[str, ca.SX]) -> ca.SX:
    """The force ``[X, Y, Z]`` of a wrench unpacked by name (:data:`catapult.contract.model.WRENCH`)."""
    return ca.vertcat(*(wrench[n] for n in ("X", "Y", "Z")))


def _hook_output(body: Body) -> str:
    """The output of the hook's wrench on the UAV (axes c about the hook): computed from the UAV's equations
    in the one-body model, the hook's own load in the two-body model."""
    return "hook_wrench" if body is Body.TWO_BODY else "attachment_wrench"


def _two_body_channels(x: ca.SX, xdot: ca.SX, out: dict[str, ca.SX], u: ca.SX, p: ca.SX) -> list[tuple[str, ca.SX]]:
    """The UAV on its hook: its own motion, the hook's deflection and energy, and the one-body model's hook
    wrench at the cart's state and inputs (the quasi-static load the two-body hook oscillates about) with the
    hook force's excess over it."""
    uav, uav_rate = x[_UAV_STATE], xdot[_UAV_STATE]
    v, omega = uav[_VELOCITY], uav[_OMEGA]
    accel = uav_rate[_VELOCITY] + ca.cross(omega, v)  # its centre of mass, axes c
    rigid = load("cart_outputs", compiled=False).call({"x": x[: STATE.size], "u": u, "p": p})["attachment_wrench"]
    deflection = _output(out, "hook_deflection")
    d = ca.vertcat(*(deflection[f"d_{a}"] for a in _AXES))
    theta = ca.vertcat(*(deflection[f"theta_{a}"] for a in _AXES))
    rate = _output(out, "hook_deflection_rate")
    power = _output(out, "hook_power")
    force, rigid_force = _force(_output(out, "hook_wrench")), _force(OUTPUTS["attachment_wrench"].unpack(rigid))
    return [
        *_named("uav_accel_", "_mps2", accel, ("x", "y", "z")),
        *_named("uav_", "_f_m", uav[_POSITION], ("x", "y", "z")),
        ("uav_height_m", -uav[_Z]),
        *_named("uav_v", "_f_mps", uav_rate[_POSITION], ("x", "y", "z")),
        ("uav_climb_rate_mps", -uav_rate[_Z]),
        ("uav_speed_mps", ca.norm_2(uav_rate[_POSITION])),
        *_named("hook_d", "_m", d, _AXES),
        *_named("hook_theta", "_rad", theta, _AXES),
        ("hook_deflection_m", ca.norm_2(d)),
        ("hook_rotation_rad", ca.norm_2(theta)),
        ("hook_relative_speed_mps", ca.norm_2(ca.vertcat(*(rate[f"d_{a}dot"] for a in _AXES)))),
        ("hook_energy_J", power["energy"]),
        ("hook_dissipation_W", power["dissipation"]),
        ("hook_force_N", ca.norm_2(force)),
        *_named("hook_rigid_", "", rigid, ("X_N", "Y_N", "Z_N", "L_Nm", "M_Nm", "N_Nm")),
        ("hook_rigid_force_N", ca.norm_2(rigid_force)),
        # Signed: how much more force the hook carries than the one-body model's at the same state and inputs.
        ("hook_force_excess_N", ca.norm_2(force) - ca.norm_2(rigid_force)),
    ]


def _cart_expressions(
    kind: SegmentKind,
    motor: MotorProfile | None,
    uav: TableSpec | None,
    release: ReleaseMode,
    t: ca.SX,
    x: ca.SX,
    launch_vector: ca.SX,
    brake: BrakeSpec | None = None,
    uniform_rail: bool = False,
) -> _Expressions:
    """The cart (with or without the UAV): thrust law, affine along-track acceleration, outputs (without the
    rails' ripple terms over a uniform rail, :func:`catapult.model.rail.model_parameters`)."""
    ode, outputs = (load(name, compiled=False) for name in kind.body.value)
    p = model_parameters(launch_vector[_P], uniform_rail)
    attached = kind.body.attached
    u_rest = ca.vertcat(uav_thrust(uav, t, launch_vector)) if attached else ca.SX(0, 1)
    dyn = affine_dynamics(ode, outputs, x, u_rest, p)
    thrust = motor_thrust(kind.law, motor, t, launch_vector, dyn, brake)
    u = ca.vertcat(thrust, u_rest)
    xdot = dyn.xdot0 + thrust * dyn.xdot_f
    out = dict(zip(outputs.name_out(), outputs(x, u, p), strict=True))  # positional: the state is x or x2
    channels = [("thrust_N", thrust)]
    if attached:
        channels.append(("uav_thrust_N", CART_INPUTS.unpack(u)["T_uav"]))
    channels += [
        ("accel_track_mps2", dyn.a0 + dyn.b * thrust),
        *_track_channels(dyn.track, xdot[: STATE.size], x[: STATE.size]),  # the cart's
        *_container_channels(out),
    ]
    if kind.body is Body.TWO_BODY:
        channels += [*_named("hook_", "", out["hook_wrench"], ("X_N", "Y_N", "Z_N", "L_Nm", "M_Nm", "N_Nm")),
                     *_two_body_channels(x, xdot, out, u, p)]
    elif attached:
        uav_position = out["uav_position"]
        uav_velocity = ca.jtimes(uav_position, x, xdot)
        channels += [
            *_named("hook_", "", out["attachment_wrench"], ("X_N", "Y_N", "Z_N", "L_Nm", "M_Nm", "N_Nm")),
            ("hook_force_N", ca.norm_2(_force(_output(out, "attachment_wrench")))),
            *_named("uav_accel_", "_mps2", out["uav_accel"], ("x", "y", "z")),
            *_named("uav_", "_f_m", uav_position, ("x", "y", "z")),
            ("uav_height_m", -_output(out, "uav_position")["z"]),
            *_named("uav_v", "_f_mps", uav_velocity, ("x", "y", "z")),
            ("uav_climb_rate_mps", -OUTPUTS["uav_position"].unpack(uav_velocity)["z"]),
            ("uav_speed_mps", ca.norm_2(uav_velocity)),
        ]
    return _Expressions(xdot, _cart_events(kind, release, out, launch_vector), channels)


def _uav_expressions(uav: TableSpec | None, t: ca.SX, x: ca.SX, launch_vector: ca.SX) -> _Expressions:
    """The UAV in free flight: pole at its centre of mass, its body axes, angles relative to m."""
    ode, outputs = (load(name, compiled=False) for name in Body.UAV.value)
    p = launch_vector[_P]
    thrust = uav_thrust(uav, t, launch_vector)
    # The elevator of the pitch-attitude hold (uav_pitch_hold; zero gains give neutral controls).
    elevator = load("uav_pitch_hold", compiled=False)(x, p)
    u = ca.vertcat(thrust, elevator)
    xdot = ode(x, u, p)
    alpha_airspeed = OUTPUTS["alpha_airspeed"].unpack(outputs(x, u, p))
    channels = [
        ("thrust_N", thrust),
        ("elevator_rad", elevator),
        ("alpha_rad", alpha_airspeed["alpha"]),
        ("airspeed_mps", alpha_airspeed["airspeed"]),
        *_motion_channels(x, xdot),
    ]
    events = [
        (EventSpec(EventKind.UAV_GROUND, Direction.FALLING), -x[_Z]),
        (EventSpec(EventKind.UAV_PITCH_LIMIT, Direction.RISING), ca.fabs(x[_THETA]) - PITCH_LIMIT_RAD),
    ]
    return _Expressions(xdot, events, channels)


@cache
def _build(
    kind: SegmentKind,
    motor: MotorProfile | None,
    uav: TableSpec | None,
    release: ReleaseMode,
    settings: IntegratorSettings,
    brake: BrakeSpec | None = None,
    uniform_rail: bool = False,
) -> SegmentModel:
    t, x, launch_vector = ca.SX.sym("t"), kind.body.state.casadi_sym(ca.SX), LAUNCH_VECTOR.casadi_sym(ca.SX)
    if kind.body is Body.UAV:
        expr = _uav_expressions(uav, t, x, launch_vector)
    else:
        expr = _cart_expressions(kind, motor, uav, release, t, x, launch_vector, brake, uniform_rail)
    rhs = ca.cse(expr.rhs)
    g = ca.vertcat(*[e for _, e in expr.events])
    extras = [(n, e) for n, e in expr.channels if n in _MONITORED[kind.body.name]]
    derived = [(n, e) for n, e in expr.channels if n in _DERIVED[kind.body.name]]
    name = kind.name.lower()
    opts = JIT_OPTIONS if settings.jit else {}

    def of_time_state_launch(suffix: str, exprs: list[ca.SX], out: str) -> ca.Function:
        return ca.Function(f"{name}_{suffix}", [t, x, launch_vector], [ca.cse(ca.vertcat(*exprs))],
                           ["t", "x", "launch_vector"], [out], opts)

    monitor = of_time_state_launch("monitor", [g, *[e for _, e in extras]], "m")
    channels = of_time_state_launch("channels", [e for _, e in expr.channels], "values")
    derived_fun = of_time_state_launch("derived", [e for _, e in derived], "values")  # compiled as its block only
    events = tuple(spec for spec, _ in expr.events)
    rates = ca.jtimes(g, x, rhs) + ca.jacobian(g, t)  # dg/dt along the trajectory, then d2g/dt2
    event_rates = ca.Function(
        f"{name}_event_rates",
        [t, x, launch_vector],
        [ca.cse(ca.vertcat(rates, ca.jtimes(rates, x, rhs) + ca.jacobian(rates, t)))],
    )
    rhs_fun = ca.Function(f"{name}_rhs", [t, x, launch_vector], [rhs])
    held = ((_held_step(f"{name}_held_step", rhs_fun, monitor, t, x, launch_vector),)
            if isinstance(motor, HeldThrust) else ())
    # Compiled with the integrator (one cached library per segment); a profile table or a braking schedule is
    # part of the expressions, so a segment driven by one stays on the virtual machine.
    integrator = TimeScaledIntegrator(
        name,
        t,
        x,
        launch_vector,
        rhs,
        monitor,
        settings,
        companions=(
            event_rates,
            rhs_fun,
            channels,
            *(f.map(f"{f.name()}_block", "serial", settings.chunk_steps, [2], []) for f in (channels, derived_fun)),
            *held,
        ),
        compile=not isinstance(motor, TableSpec) and uav is None and brake is None,
    )
    event_rates, rhs_fun, channels, channels_block, derived_block, *held_step = integrator.companions
    return SegmentModel(
        kind=kind,
        integrator=integrator,
        events=events,
        monitor=integrator.monitor,
        monitor_names=(*(spec.label for spec in events), *(n for n, _ in extras)),
        derived_names=tuple(n for n, _ in derived),
        event_rates=event_rates,
        rhs=rhs_fun,
        channels=channels,
        channel_names=tuple(n for n, _ in expr.channels),
        channels_block=channels_block,
        derived_block=derived_block,
        held_step=held_step[0] if held_step else None,
    )


def _held_step(name: str, rhs: ca.Function, monitor: ca.Function, t: ca.SX, x: ca.SX, launch_vector: ca.SX
               ) -> ca.Function:
    """``(t, x, launch_vector, h) -> [x(t + h); monitor(t + h)]`` by :data:`HELD_RK4_STEPS` classical Runge-Kutta
    steps of ``rhs`` (the segment's held command is in ``launch_vector``)."""
    h = ca.SX.sym("h")
    step = h / HELD_RK4_STEPS
    time, state = t, x
    for _ in range(HELD_RK4_STEPS):
        k1 = rhs(time, state, launch_vector)
        k2 = rhs(time + step / 2, state + step / 2 * k1, launch_vector)
        k3 = rhs(time + step / 2, state + step / 2 * k2, launch_vector)
        k4 = rhs(time + step, state + step * k3, launch_vector)
        state = state + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        time = time + step
    out = ca.vertcat(state, monitor(t + h, state, launch_vector))
    return ca.Function(name, [t, x, launch_vector, h], [ca.cse(out)], ["t", "x", "launch_vector", "h"], ["out"])


def segment_model(
    kind: SegmentKind, motor: MotorProfile, uav: TableSpec | None, release: ReleaseMode, settings: IntegratorSettings,
    brake: BrakeSpec | None = None, uniform_rail: bool = False,
) -> SegmentModel:
    """The (cached) model of segment ``kind``; arguments a segment does not use do not split the cache.

    Parameters
    ----------
    kind : SegmentKind
        The segment.
    motor : MotorProfile
        What drives the motor.
    uav : TableSpec or None
        A UAV thrust table in time, or None.
    release : ReleaseMode
        When the UAV is released.
    settings : IntegratorSettings
        The integrator's settings.
    brake : BrakeSpec, optional
        The cart's braking schedule after the release (``CART_BRAKING``; ``launch.brake_force_N`` when None).
    uniform_rail : bool
        The rails are uniform (:func:`catapult.model.rail.is_uniform`): the cart's segments are built without the
        ripple's terms (the UAV's flight does not touch the rails); then valid only for such configurations.
    """
    # The commanded acceleration is an entry of launch_vector, not part of the expression.
    shape = ConstantAcceleration() if isinstance(motor, ConstantAcceleration) else motor
    motor_key = shape if kind.law is MotorLaw.PROFILE else None
    uav_key = uav if kind.body is not Body.CART else None
    release_key = release if kind.body.attached else ReleaseMode.END_OF_POWERED
    brake_key = brake if kind is SegmentKind.CART_BRAKING else None
    uniform_key = uniform_rail and kind.body is not Body.UAV
    return _build(kind, motor_key, uav_key, release_key, settings, brake_key, uniform_key)
