"""The launch (paper section 8): the attached pair, then the cart and the UAV as two bodies.

1. **Rest** (:func:`catapult.model.equilibrium.initial_state`): the pair levitates in static equilibrium at the
   start of the track (``x_m = 0``), the motor holding it against the along-track part of gravity, the
   UAV's propeller off.
2. **Attached** (``cart_ode``): from ``t = 0`` the motor follows the launch profile over the powered
   section and the UAV's propeller runs; beyond the powered section (``x_m >= track.powered_length_m``)
   the brake acts. The phase ends at the release (``launch.release``: end of the powered section, a speed,
   or the hook's longitudinal force falling to a threshold), or earlier at a rail contact or a stop.
   With ``model="two-body"`` the attached phase integrates ``two_body_ode`` instead: the cart and the UAV each
   with their own state, joined by the compliant hook, from the rest state with the hook at its
   quasi-static deflection (:func:`catapult.model.attachment.quasi_static_state`); the release opens the
   hook, and each body continues from its own state.
3. **After release**, two bodies from the state of the pair at release:

   * the cart alone (``cart_alone_ode``): coasting while still in the powered section, then braked by
     ``launch.brake_force_N`` opposing its motion (or by the profile's braking schedule along the rails,
     :class:`catapult.model.profiles.BrakeSchedule`), until it stops, overruns the end of the track or touches
     a rail;
   * the UAV in free flight (``uav_ode`` from ``release_state``) for ``SimulationOptions.uav_flight_time_s``
     or until it comes down to ``z_f = 0``.

Every transition is an event located to ``SimulationOptions.event_time_tol_s``
(:mod:`catapult.simulate.engine`).
"""

from __future__ import annotations

import os
import threading
from dataclasses import replace

import numpy as np

from catapult.contract.enums import coerce
from catapult.contract.model import CART_INPUTS, STATE
from catapult.model.attachment import quasi_static_state
from catapult.model.equilibrium import LevitationImpossible, initial_state, rest_equilibrium
from catapult.model.parameters import P_NAMES, CatapultConfig, ReleaseMode, default_config
from catapult.model.profiles import ProfileTable
from catapult.model.rail import is_uniform
from catapult.runtime.functions import load
from catapult.simulate.checks import check_launch
from catapult.simulate.closed_loop import ControlRecord, SampledController, check_controller, run_closed_loop
from catapult.simulate.engine import LocatedEvent, SegmentRun, run_segment
from catapult.simulate.errors import InputRejected
from catapult.simulate.events import EventKind
from catapult.simulate.integrators import IntegratorSettings
from catapult.simulate.options import AttachmentModel, IntegratorKind, SimulationOptions
from catapult.simulate.result import Contact, Event, LaunchResult, TimeSeries
from catapult.simulate.segments import SegmentKind, segment_model
from catapult.simulate.thrust import (
    LAUNCH_VECTOR,
    BrakeSpec,
    ConstantAcceleration,
    HeldThrust,
    MotorProfile,
    TableSpec,
    brake_spec,
    launch_vector,
    resolve_profile,
    table_spec,
)

__all__ = ["initial_state", "simulate_launch"]

_X_F = STATE.index("x_f")
_P = LAUNCH_VECTOR.span(P_NAMES[0], P_NAMES[-1])


def _rest_state(config: CatapultConfig) -> np.ndarray:
    """:func:`catapult.model.equilibrium.initial_state`, a missing rest state rejected as bad input (exit 2).

    Parameters
    ----------
    config : CatapultConfig
        The catapult.
    """
    try:
        return initial_state(config)
    except LevitationImpossible as exc:
        raise InputRejected(f"no levitated rest state: {exc}", field=exc.field) from None


def _describe_profile(motor: MotorProfile, acceleration: float) -> str:
    if isinstance(motor, ConstantAcceleration):
        return f"constant acceleration {acceleration:.6g} m/s^2"
    return f"table {motor.quantity.value}({motor.axis.value}), {len(motor.knots)} knots"


def _uav_thrust(uav_thrust: ProfileTable | float | None, table: ProfileTable | None, config: CatapultConfig
                ) -> tuple[TableSpec | None, float]:
    """The UAV thrust: a time table, or a constant (argument, then the motor table's, then the config's)."""
    if isinstance(uav_thrust, ProfileTable):
        return table_spec(uav_thrust), config.launch.uav_thrust_N
    if uav_thrust is not None:
        return None, float(uav_thrust)
    if table is not None and table.uav_thrust_N is not None:
        return None, float(table.uav_thrust_N)
    return None, config.launch.uav_thrust_N


class _Launch:
    """One launch: the segment models, the launch vector and the numerical settings."""

    def __init__(self, config: CatapultConfig, motor: MotorProfile, uav: TableSpec | None, vector: np.ndarray,
                 options: SimulationOptions, brake: BrakeSpec | None = None,
                 model: AttachmentModel = AttachmentModel.RIGID) -> None:
        self.config, self.motor, self.uav, self.vector, self.options = config, motor, uav, vector, options
        self.brake, self.model = brake, model
        self.uniform_rail = is_uniform(config)  # the segments are then built without the ripple's terms
        two_body = model is AttachmentModel.TWO_BODY
        self.powered = SegmentKind.TWO_BODY_POWERED if two_body else SegmentKind.PAIR_POWERED
        self.braking = SegmentKind.TWO_BODY_BRAKING if two_body else SegmentKind.PAIR_BRAKING
        self.settings = IntegratorSettings.from_options(options)
        self.events: list[Event] = []
        self.contact: Contact | None = None
        self.record: ControlRecord | None = None

    def run(self, kind: SegmentKind, t0: float, x0: np.ndarray, t_limit: float,
            carried: dict[str, float] | None = None) -> SegmentRun:
        model = segment_model(kind, self.motor, self.uav, self.config.launch.release, self.settings, self.brake,
                              self.uniform_rail)
        run = run_segment(model, self.vector, t0, x0, t_limit=t_limit, dt=self.options.output_step_s,
                          xtol=self.options.event_time_tol_s, carried=carried)
        if run.event is None:
            if kind is not SegmentKind.UAV_FLIGHT:
                self._record(run, EventKind.TIME_LIMIT, run.t[-1], 0.0)
        else:
            self._located(run, run.event)
        return run

    def _record(self, run: SegmentRun, kind: EventKind, time_s: float, bracket_s: float,
                container: int | None = None) -> Event:
        model = run.model
        values = dict(zip(model.channel_names, model.channel_table(np.array([time_s]), run.x[-1:], self.vector)[0],
                          strict=True))
        if model.kind is SegmentKind.UAV_FLIGHT:
            position, speed = float(run.x[-1, _X_F]), float(values["speed_mps"])
        else:
            position, speed = float(values["x_track_m"]), float(values["v_track_mps"])
        event = Event(kind, model.kind.phase, float(time_s), float(bracket_s), position, speed, container)
        self.events.append(event)
        return event

    def _located(self, run: SegmentRun, located: LocatedEvent) -> None:
        contacts = [s.index for s in located.specs if s.kind is EventKind.RAIL_CONTACT]
        for spec in located.specs:
            event = self._record(run, spec.kind, located.time_s, located.bracket_s, spec.index)
            if spec.kind is EventKind.RAIL_CONTACT and self.contact is None:
                self.contact = Contact(event.time_s, contacts[0], tuple(contacts), event.position_m,
                                       event.speed_mps, event.phase)

    def controlled(self, x0: np.ndarray, controller: SampledController) -> list[SegmentRun]:
        """The powered pair from rest under ``controller`` (:func:`~catapult.simulate.closed_loop.run_closed_loop`)
        until its first event or the time limit."""
        model = segment_model(SegmentKind.PAIR_POWERED, HeldThrust(), self.uav, self.config.launch.release,
                              self.settings, self.brake, self.uniform_rail)
        # Until the first command arrives the drive holds the cart at rest: the rest state's thrust, commanded
        # through the motor's force factor.
        holding = float(rest_equilibrium(self.config).u[0]) / self.config.motor.force_factor
        run, self.record = run_closed_loop(model, self.vector, x0, controller, holding_thrust_N=holding,
                                           t_limit=self.options.max_attached_time_s,
                                           xtol=self.options.event_time_tol_s)
        if run.event is None:
            self._record(run, EventKind.TIME_LIMIT, run.t[-1], 0.0)
        else:
            self._located(run, run.event)
        return [run]

    def attached(self, x0: np.ndarray, controller: SampledController | None = None) -> list[SegmentRun]:
        """The pair from rest until release or the end of the run (the powered part under ``controller`` when
        given)."""
        if controller is None:
            runs = [self.run(self.powered, 0.0, x0, self.options.max_attached_time_s)]
        else:
            runs = self.controlled(x0, controller)
        event = runs[-1].event
        if event is not None and {s.kind for s in event.specs} == {EventKind.POWERED_END}:
            runs.append(self.run(self.braking, event.time_s, event.state,
                                 self.options.max_attached_time_s, carried=runs[-1].end_values))
        return runs

    def cart(self, release: SegmentRun) -> list[SegmentRun]:
        """The cart alone from the release until it stops, overruns or touches a rail."""
        event = release.event
        assert event is not None
        kinds = {s.kind for s in event.specs}
        t_limit = event.time_s + self.options.max_cart_time_s
        in_braking = (release.model.kind is self.braking or EventKind.POWERED_END in kinds
                      or self.config.launch.release is ReleaseMode.END_OF_POWERED)
        x_cart = event.state[: STATE.size]  # the cart's part of the two-body state
        if in_braking:
            return [self.run(SegmentKind.CART_BRAKING, event.time_s, x_cart, t_limit)]
        runs = [self.run(SegmentKind.CART_COASTING, event.time_s, x_cart, t_limit)]
        end = runs[-1].event
        if end is not None and {s.kind for s in end.specs} == {EventKind.POWERED_END}:
            runs.append(self.run(SegmentKind.CART_BRAKING, end.time_s, end.state, t_limit,
                                 carried=runs[-1].end_values))
        return runs

    def uav_flight(self, release: LocatedEvent) -> SegmentRun:
        """The UAV from the release, for the flight time or until it comes down to z_f = 0."""
        if self.model is AttachmentModel.TWO_BODY:  # the hook opens: the UAV goes on from its own state
            x_uav = release.state[STATE.size:]
        else:
            p = self.vector[_P]
            x_uav = np.array(load("release_state")(release.state, p), dtype=float).ravel()
        return self.run(SegmentKind.UAV_FLIGHT, release.time_s, x_uav,
                        release.time_s + self.options.uav_flight_time_s)


def _two_body_start(x0: np.ndarray, vector: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The two-body state at the start: the pair's state ``x0``, the UAV on its hook at the quasi-static
    deflection under the loads with the inputs ``u`` (the rest state's holding thrust, the propeller off)."""
    return quasi_static_state(x0, u, vector[_P]).state


#: Held while a launch integrates: the segments' integrators and point calls share one buffer each.
_ONE_AT_A_TIME = threading.RLock()


def simulate_launch(
    config: CatapultConfig | None = None,
    profile: ProfileTable | ConstantAcceleration | str | os.PathLike[str] | None = None,
    *,
    integrator: IntegratorKind | str | None = None,
    options: SimulationOptions | None = None,
    uav_thrust: ProfileTable | float | None = None,
    initial: np.ndarray | None = None,
    model: AttachmentModel | str = AttachmentModel.RIGID,
    controller: SampledController | None = None,
) -> LaunchResult:
    """Simulate a launch (paper section 8) and return its time series, events and summary.

    Launches run one at a time in a process: the integrators of a segment, built once per process, call
    compiled code through one buffer each, so calls from several threads wait for each other (a lock) instead
    of sharing those buffers. Studies run launches in parallel in separate processes
    (:mod:`catapult.studies`). The tables of a result (channels, summary) may be read from several threads.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    profile : ProfileTable, ConstantAcceleration, str or path, optional
        The motor profile: ``None`` or ``"constant"`` for the constant acceleration
        ``launch.acceleration_mps2`` of the paper, a :class:`~catapult.model.profiles.ProfileTable` (thrust or
        acceleration against time or distance along the rails), or the path of a ``catapult-profile/1``
        file (as written by the optimiser).
    integrator : IntegratorKind or str, optional
        ``cvodes`` (default), ``idas``, ``rk`` or ``collocation``; overrides ``options.integrator``.
    options : SimulationOptions, optional
        Tolerances, output step, horizons.
    uav_thrust : ProfileTable or float, optional
        The UAV's thrust [N]: a thrust table against time, or a constant; by default the profile file's
        ``uav_thrust_N`` if it has one, else ``launch.uav_thrust_N``.
    initial : numpy.ndarray, optional
        Start state of the pair (12); the rest state of :func:`catapult.model.equilibrium.initial_state` by default.
        With ``model="two-body"`` the UAV starts on it with the hook at its quasi-static deflection (under the
        loads without thrust for a given state).
    model : AttachmentModel or str
        ``"rigid"`` (default: cart and UAV as one rigid body, ``cart_ode``) or ``"two-body"`` (each with its
        own momentum laws, joined by the compliant hook, ``two_body_ode``; stiff: the attachment's modes are
        near 50 Hz, so the launch takes more integration steps, see ``benchmarks/README.md``).
    controller : SampledController, optional
        A discrete launch controller (:class:`catapult.control.LqrController`, or any
        :class:`~catapult.simulate.closed_loop.SampledController`) that flies the motor in the powered section
        (:mod:`catapult.simulate.closed_loop`); ``profile`` then gives only the braking and the UAV's thrust (and
        the rejections before integrating), the controller its own reference. The result's ``control`` holds
        its samples.

    Returns
    -------
    LaunchResult
        With a ``contact`` when a container touched a rail (the run then stops).

    Raises
    ------
    InputRejected
        Before integrating: the cart cannot levitate, the track is too short to brake it, a thrust is
        beyond its limit, a bad option.
    catapult.model.profiles.ProfileError
        An unreadable or invalid profile file (the message names the field).
    SimulationError
        The integrator failed or the state became non-finite (the message says where).
    """
    config = default_config() if config is None else config
    model = coerce(AttachmentModel, model, field="model", error=InputRejected)
    options = SimulationOptions() if options is None else options
    if integrator is not None:
        options = replace(options, integrator=integrator)
    motor, table = resolve_profile(profile)
    if controller is not None:
        controller = check_controller(controller)
        if model is not AttachmentModel.RIGID:
            raise InputRejected(f"controller with model = {model.value!r}: the closed loop flies the pair as one rigid "
                                "body (cart_ode); expected model = 'rigid'", field="controller")
    uav_spec, uav_value = _uav_thrust(uav_thrust, table, config)
    acceleration = (motor.acceleration_mps2 if isinstance(motor, ConstantAcceleration)
                    and motor.acceleration_mps2 is not None else config.launch.acceleration_mps2)
    brake = brake_spec(table.braking if table is not None else None)
    check_launch(config, motor, acceleration_mps2=acceleration, uav_thrust_N=uav_value, uav=uav_spec,
                 horizon_s=options.max_attached_time_s, brake=brake)
    vector = launch_vector(config, acceleration_mps2=acceleration, uav_thrust_N=uav_value)
    x0 = _rest_state(config) if initial is None else np.asarray(initial, dtype=float).reshape(STATE.size)
    if model is AttachmentModel.TWO_BODY:
        # At rest the motor holds the pair (the rest equilibrium's thrust); a given start state takes the hook's
        # deflection under its loads without thrust.
        rest_u = rest_equilibrium(config).u if initial is None else np.zeros(CART_INPUTS.size)
        x0 = _two_body_start(x0, vector, rest_u)

    with _ONE_AT_A_TIME:
        launch = _Launch(config, motor, uav_spec, vector, options, brake, model)
        attached = launch.attached(x0, controller)
        last = attached[-1]
        released = last.event is not None and any(s.kind is EventKind.RELEASE for s in last.event.specs)
        cart = uav = None
        if released and launch.contact is None:
            assert last.event is not None
            uav = TimeSeries.from_runs("uav", [launch.uav_flight(last.event)])
            cart = TimeSeries.from_runs("cart", launch.cart(last))
    events = tuple(sorted(launch.events, key=lambda e: e.time_s))
    described = _describe_profile(motor, acceleration) if controller is None else f"controller {controller!r}"
    return LaunchResult(config, described, options, TimeSeries.from_runs("attached", attached), cart, uav,
                        events, launch.contact, model, launch.record)
