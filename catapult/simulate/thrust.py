"""Motor and UAV thrust as CasADi expressions of time, state and parameters (paper section 8).

The launch vector ``launch_vector`` every phase integrates with is ``p`` (:data:`catapult.model.parameters.P_NAMES`)
followed by :data:`LAUNCH_NAMES`, so one integrator serves every configuration. A motor profile is one of

* :class:`ConstantAcceleration`, the paper's launch (section 8): the motor holds a commanded along-track
  acceleration of the cart exactly. ``cart_ode`` is affine in the motor thrust ``F``, so the along-track
  acceleration of the pole is ``a(x, F) = a0(x) + b(x) F`` and the thrust is ``F = (a_cmd - a0) / b``
  (:func:`affine_dynamics` builds ``a0`` and ``b`` from the exported functions);
* a :class:`catapult.model.profiles.ProfileTable` of thrust or acceleration against time or distance along the
  rails ``x_m`` (``track.x_m``), linear between knots and held beyond them (:func:`piecewise_linear`).

* :class:`HeldThrust`, a sampled controller's command (:mod:`catapult.simulate.closed_loop`): the thrust is the
  entry :data:`HELD_THRUST` of the launch vector, which the closed loop sets for every interval it is held.

Motor limit: every motor thrust command is clipped to ``[-motor.max_force_N, motor.max_force_N]``; while the clip
is active an acceleration command is not met (the result reports ``thrust_saturated``). A thrust table
beyond the limit is rejected before integrating (:mod:`catapult.simulate.checks`). The motor delivers
``motor.force_factor`` times the clipped command (1 for a calibrated drive): an acceleration command is met
exactly only with the factor the inversion assumes, 1.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from enum import Enum

import casadi as ca
import numpy as np

from catapult.contract import schema
from catapult.contract.layout import Entry, Layout
from catapult.contract.model import OUTPUTS
from catapult.contract.schema import P
from catapult.model.parameters import CatapultConfig, config_vector
from catapult.model.profiles import CONSTANT_PROFILE, Axis, BrakeSchedule, ProfileTable, Quantity, load_profile
from catapult.simulate.errors import InputRejected

__all__ = [
    "HELD_THRUST",
    "LAUNCH_NAMES",
    "LAUNCH_VECTOR",
    "AffineDynamics",
    "BrakeSpec",
    "ConstantAcceleration",
    "HeldThrust",
    "MotorLaw",
    "MotorProfile",
    "TableSpec",
    "affine_dynamics",
    "brake_spec",
    "held",
    "launch_index",
    "launch_vector",
    "motor_thrust",
    "piecewise_linear",
    "resolve_profile",
    "table_spec",
    "uav_thrust",
]

#: Entries of the launch vector ``launch_vector`` after ``p``, named as the configuration fields they come from.
LAUNCH_NAMES: tuple[str, ...] = (
    "launch.acceleration_mps2",
    "motor.max_force_N",
    "launch.brake_force_N",
    "launch.uav_thrust_N",
    "launch.release_speed_mps",
    "launch.release_hook_force_N",
    "motor.force_factor",
)
#: Name of the last entry of the launch vector: the thrust command [N] a sampled controller holds
#: (:class:`HeldThrust`; 0 and unused for every other motor profile).
HELD_THRUST = "held_thrust_N"
#: Layout of the launch vector ``launch_vector = [p, launch values, held thrust]`` of the simulator's segments.
LAUNCH_VECTOR = Layout(
    "launch_vector", [*P.items, *(Entry(n, schema.param(n).unit, doc=schema.param(n).doc) for n in LAUNCH_NAMES),
                      Entry(HELD_THRUST, "N", doc="Thrust command held by a sampled controller")]
)


def launch_index(name: str) -> int:
    """Index of ``name`` (``"group.field"``) in the launch vector ``launch_vector``.

    Parameters
    ----------
    name : str
        A name of :data:`LAUNCH_VECTOR`.
    """
    return LAUNCH_VECTOR.index(name)


def launch_vector(
    config: CatapultConfig, *, acceleration_mps2: float | None = None, uav_thrust_N: float | None = None
) -> np.ndarray:
    """``launch_vector = [p, launch values]`` for ``config`` (overrides replace the configuration's values).

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    acceleration_mps2 : float, optional
        Replaces ``launch.acceleration_mps2`` [m/s^2].
    uav_thrust_N : float, optional
        Replaces ``launch.uav_thrust_N`` [N].
    """
    overrides = {HELD_THRUST: 0.0}  # set by the closed loop (catapult.simulate.closed_loop)
    if acceleration_mps2 is not None:
        overrides["launch.acceleration_mps2"] = acceleration_mps2
    if uav_thrust_N is not None:
        overrides["launch.uav_thrust_N"] = uav_thrust_N
    return config_vector(config, LAUNCH_VECTOR, overrides)


@dataclass(frozen=True)
class ConstantAcceleration:
    """The paper's constant horizontal acceleration (section 8), held exactly by the motor.

    The acceleration is that of the cart's centre of mass along the rails ``x_m``: horizontal on a level
    track (the default), along the base on an inclined one.

    Attributes
    ----------
    acceleration_mps2 : float or None
        Commanded along-track acceleration of the cart [m/s^2]; ``None`` takes ``launch.acceleration_mps2``.
    """

    acceleration_mps2: float | None = None

    def __post_init__(self) -> None:
        value = self.acceleration_mps2
        if value is not None and not (isinstance(value, int | float) and math.isfinite(value)):
            raise InputRejected(
                f"constant acceleration = {value!r} m/s^2: expected a finite number", field="launch.acceleration_mps2"
            )


@dataclass(frozen=True)
class TableSpec:
    """A :class:`~catapult.model.profiles.ProfileTable` as a hashable value (knots and values as tuples).

    Attributes
    ----------
    axis : Axis
        Time or position.
    quantity : Quantity
        Thrust or acceleration.
    knots, values : tuple of float
        The table.
    """

    axis: Axis
    quantity: Quantity
    knots: tuple[float, ...]
    values: tuple[float, ...]


@dataclass(frozen=True)
class HeldThrust:
    """The thrust command of a sampled controller, held between its samples: the launch vector's entry
    :data:`HELD_THRUST`, set by :mod:`catapult.simulate.closed_loop` for every interval of the hold."""


#: What drives the motor during the powered section.
MotorProfile = ConstantAcceleration | TableSpec | HeldThrust


@dataclass(frozen=True)
class BrakeSpec:
    """A :class:`~catapult.model.profiles.BrakeSchedule` as a hashable value: the cart's braking force [N] held
    from each position along the rails [m] to the next.

    Attributes
    ----------
    position_m, brake_force_N : tuple of float
        The schedule.
    """

    position_m: tuple[float, ...]
    brake_force_N: tuple[float, ...]


def brake_spec(schedule: BrakeSchedule | None) -> BrakeSpec | None:
    """The hashable form of ``schedule`` (None for None).

    Parameters
    ----------
    schedule : BrakeSchedule or None
        The schedule.
    """
    if schedule is None:
        return None
    return BrakeSpec(tuple(float(x) for x in schedule.position_m), tuple(float(b) for b in schedule.brake_force_N))


def held(knots: tuple[float, ...], values: tuple[float, ...], s: ca.SX) -> ca.SX:
    """``values[i]`` from ``knots[i]`` to ``knots[i + 1]`` at ``s`` (zero-order hold; ``values[0]`` before the
    first knot), the same function as :meth:`catapult.model.profiles.BrakeSchedule.__call__`.

    Parameters
    ----------
    knots, values : tuple of float
        The schedule, knots increasing.
    s : casadi.SX
        Where to read it.
    """
    out = ca.SX(values[0])
    for k, v0, v1 in zip(knots[1:], values[:-1], values[1:], strict=True):
        if v1 != v0:
            out = out + (v1 - v0) * (s >= k)
    return out


def table_spec(table: ProfileTable) -> TableSpec:
    """The hashable form of ``table``.

    Parameters
    ----------
    table : ProfileTable
        The table.
    """
    return TableSpec(
        table.axis, table.quantity, tuple(float(k) for k in table.knots), tuple(float(v) for v in table.values)
    )


def resolve_profile(
    profile: ProfileTable | ConstantAcceleration | str | os.PathLike[str] | None,
) -> tuple[MotorProfile, ProfileTable | None]:
    """Turn the ``profile`` argument of :func:`~catapult.simulate.simulate_launch` into a motor profile.

    ``None`` and ``"constant"`` are the constant acceleration of the configuration; another string or a
    path is a ``catapult-profile/1`` file (:func:`catapult.model.profiles.load_profile`, which raises
    :class:`catapult.model.profiles.ProfileError` naming the field). Returns the profile and the table it came
    from (``None`` for the constant acceleration).

    Parameters
    ----------
    profile : ProfileTable, ConstantAcceleration, str, path or None
        As for ``simulate_launch``.
    """
    if profile is None or (isinstance(profile, str) and profile == CONSTANT_PROFILE):
        return ConstantAcceleration(), None
    if isinstance(profile, ConstantAcceleration):
        return profile, None
    if isinstance(profile, ProfileTable):
        return table_spec(profile), profile
    table = load_profile(profile)
    return table_spec(table), table


def piecewise_linear(knots: tuple[float, ...], values: tuple[float, ...], s: ca.SX) -> ca.SX:
    """Linear interpolation of ``values`` over ``knots`` at ``s``, constant beyond the ends.

    Written as ``v_0 + sum_i slope_i (clip(s, k_i, k_{i+1}) - k_i)``, the same function as
    :meth:`catapult.model.profiles.ProfileTable.__call__` (``numpy.interp``).

    Parameters
    ----------
    knots, values : tuple of float
        The table, knots increasing.
    s : casadi.SX
        Where to interpolate.
    """
    out = ca.SX(values[0])
    for k0, k1, v0, v1 in zip(knots[:-1], knots[1:], values[:-1], values[1:], strict=True):
        if v1 != v0:
            out = out + (v1 - v0) / (k1 - k0) * (ca.fmin(ca.fmax(s, k0), k1) - k0)
    return out


@dataclass(frozen=True)
class AffineDynamics:
    """The dynamics of the cart split by the motor thrust ``F``, in which they are affine (exactly).

    Attributes
    ----------
    xdot0, xdot_f : casadi.SX
        ``xdot = xdot0 + F xdot_f`` (12 each).
    track : casadi.SX
        ``track`` output: distance and speed of the pole along ``x_m``, ``z_m`` and its rate.
    a0, b : casadi.SX
        Along-track acceleration of the pole ``a = a0 + b F`` [m/s^2, 1/kg]: ``a`` is the time derivative
        of ``track.xdot_m``, the first component of ``R_m/s (Vdot + Omega x V)``.
    """

    xdot0: ca.SX
    xdot_f: ca.SX
    track: ca.SX
    a0: ca.SX
    b: ca.SX

    def thrust_for(self, acceleration: ca.SX) -> ca.SX:
        """The thrust [N] that gives the along-track acceleration ``acceleration`` [m/s^2].

        Parameters
        ----------
        acceleration : casadi.SX
            The along-track acceleration [m/s^2].
        """
        return (acceleration - self.a0) / self.b


def affine_dynamics(ode: ca.Function, outputs: ca.Function, x: ca.SX, u_rest: ca.SX, p: ca.SX) -> AffineDynamics:
    """Split ``ode(x, [F, *u_rest], p)`` (``cart_ode`` or ``cart_alone_ode``) by the motor thrust ``F``.

    Parameters
    ----------
    ode : casadi.Function
        ``cart_ode``, ``cart_alone_ode`` or ``two_body_ode``.
    outputs : casadi.Function
        The matching outputs function.
    x : casadi.SX
        The state.
    u_rest : casadi.SX
        The inputs after ``F`` (the UAV thrust; empty for the cart alone).
    p : casadi.SX
        The parameter vector.
    """
    force = ca.SX.sym("F")
    xdot = ode(x, ca.vertcat(force, u_rest), p)
    xdot0 = ca.substitute(xdot, force, 0)
    xdot_f = ca.substitute(ca.jacobian(xdot, force), force, 0)
    track = outputs(x, ca.vertcat(0, u_rest), p)[outputs.index_out("track")]  # positional: x of any body
    speed = OUTPUTS["track"].unpack(track)["xdot_m"]
    return AffineDynamics(xdot0, xdot_f, track, ca.jtimes(speed, x, xdot0), ca.jtimes(speed, x, xdot_f))


class MotorLaw(Enum):
    """What the linear motor does in a segment of the track.

    Attributes
    ----------
    PROFILE
        The launch profile (powered section, cart and UAV attached).
    COAST
        No thrust (the cart alone in the powered section after an early release).
    BRAKE
        ``launch.brake_force_N``, or the profile's :class:`BrakeSpec` at the cart's position, opposing the forward
        motion (braking section, ``x_m >= track.powered_length_m``), until the cart stops (an event that ends the
        run, so the force never has to change sign).
    """

    PROFILE = "profile"
    COAST = "coast"
    BRAKE = "brake"


def motor_thrust(
    law: MotorLaw, profile: MotorProfile | None, t: ca.SX, launch_vector: ca.SX, dyn: AffineDynamics,
    brake: BrakeSpec | None = None,
) -> ca.SX:
    """Motor thrust [N] along ``x_m`` in a segment: the command clipped to ``motor.max_force_N``, times
    ``motor.force_factor`` in the powered section (the brake is another actuator).

    Parameters
    ----------
    law : MotorLaw
        The segment's law.
    profile : MotorProfile or None
        The launch profile (used by ``MotorLaw.PROFILE`` only).
    t, launch_vector : casadi.SX
        Time [s] and launch vector.
    dyn : AffineDynamics
        The cart's dynamics split by the thrust (along-track acceleration, position and speed).
    brake : BrakeSpec, optional
        The braking schedule along the rails (used by ``MotorLaw.BRAKE`` only; ``launch.brake_force_N`` when
        None).
    """
    limit = launch_vector[launch_index("motor.max_force_N")]
    if law is MotorLaw.COAST:
        return ca.SX(0)
    if law is MotorLaw.BRAKE:
        # Opposes the forward motion; the cart's run ends when it stops (speed 0), so no sign switch.
        if brake is None:
            return -launch_vector[launch_index("launch.brake_force_N")]
        return -held(brake.position_m, brake.brake_force_N, OUTPUTS["track"].unpack(dyn.track)["x_m"])
    if isinstance(profile, ConstantAcceleration):
        command = dyn.thrust_for(launch_vector[launch_index("launch.acceleration_mps2")])
    elif isinstance(profile, TableSpec):
        abscissa = t if profile.axis is Axis.TIME else OUTPUTS["track"].unpack(dyn.track)["x_m"]
        value = piecewise_linear(profile.knots, profile.values, abscissa)
        command = value if profile.quantity is Quantity.THRUST else dyn.thrust_for(value)
    elif isinstance(profile, HeldThrust):
        command = launch_vector[launch_index(HELD_THRUST)]
    else:
        raise TypeError(f"motor profile = {profile!r}: expected a ConstantAcceleration, a TableSpec or a HeldThrust")
    return launch_vector[launch_index("motor.force_factor")] * ca.fmin(ca.fmax(command, -limit), limit)


def uav_thrust(spec: TableSpec | None, t: ca.SX, launch_vector: ca.SX) -> ca.SX:
    """UAV propeller thrust [N] along ``x_c``: ``launch.uav_thrust_N`` from ``launch_vector``, or a thrust table
    in time.

    Parameters
    ----------
    spec : TableSpec or None
        A UAV thrust table in time, or None.
    t : casadi.SX
        Time [s].
    launch_vector : casadi.SX
        The launch vector.
    """
    if spec is None:
        return launch_vector[launch_index("launch.uav_thrust_N")]
    return piecewise_linear(spec.knots, spec.values, t)
