"""Checks before integrating: can the cart levitate, can the track brake it, are the profiles in range.

Each raises :class:`~catapult.simulate.errors.InputRejected` with the numbers and the fields involved.

* Levitation: the four containers' force at zero gap (the numeric levitation law of
  :mod:`catapult.model.levitation_fit`) must exceed the weight of cart and UAV normal to the rails,
  ``(m_cart + m_uav) g cos(theta_m/f) cos(phi_m/f)``.
* Braking: the speed at which the cart enters the braking section is estimated with the point mass of
  :mod:`catapult.model.point_mass` (motor or commanded acceleration, UAV thrust, the along-track part of gravity;
  no drag, which only lowers it), and the braking distance of the cart alone ``v^2 / (2 d)``, with the deceleration
  ``d = launch.brake_force_N / cart.mass_kg + g sin(theta_m/f)``, must fit in ``track.braking_length_m``. A
  profile's braking schedule replaces that constant force: its forces must lie within
  ``[0, motor.max_brake_force_N]``, and whether it stops the cart in time is the simulation's to say (an overrun).
* Tables: a thrust table within ``+-motor.max_force_N``; a UAV thrust within ``[0, uav.max_thrust_N]``,
  tabulated against time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from catapult.model import levitation_fit
from catapult.model.parameters import CatapultConfig, ReleaseMode
from catapult.model.point_mass import PointMassLaunch
from catapult.model.profiles import Axis, Quantity
from catapult.simulate.errors import InputRejected
from catapult.simulate.thrust import BrakeSpec, ConstantAcceleration, MotorProfile, TableSpec

__all__ = ["BrakingEstimate", "braking_estimate", "check_launch", "check_levitation", "check_profiles",
           "zero_gap_capacity_N"]

#: Step of the point-mass estimate of the release speed [s].
_ESTIMATE_STEP_S = 1e-3


def zero_gap_capacity_N(config: CatapultConfig) -> float:
    """Levitation force of one container at zero gap [N]: ``A_c (1 - exp(-h_fc / (2 lam)))``.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    """
    lev = config.levitation
    scale = levitation_fit.container_force_scale(lev.discs_per_container, lev.disc_diameter_m, lev.disc_thickness_m,
                                                 lev.reference_disc_diameter_m, lev.reference_disc_thickness_m,
                                                 lev.field_factor)
    return float(levitation_fit.vertical_force(0.0, scale * lev.reference_force_N, lev.decay_length_m,
                                               lev.field_cooling_height_m))


def check_levitation(config: CatapultConfig) -> None:
    """Reject a configuration whose four containers cannot carry the weight even at zero gap.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    """
    capacity = zero_gap_capacity_N(config)
    env, track = config.environment, config.track
    mass = config.cart.mass_kg + config.uav.mass_kg
    weight = mass * env.gravity_mps2 * math.cos(track.base_inclination_rad) * math.cos(track.base_bank_rad)
    if 4 * capacity <= weight:
        lev = config.levitation
        raise InputRejected(
            f"the cart cannot levitate: 4 containers x {capacity:.6g} N at zero gap = {4 * capacity:.6g} N, "
            f"expected more than the weight normal to the rails {weight:.6g} N (cart.mass_kg + uav.mass_kg = "
            f"{mass:.6g} kg, environment.gravity_mps2 = {env.gravity_mps2:.6g}); levitation.field_factor = "
            f"{lev.field_factor!r}, levitation.reference_force_N = {lev.reference_force_N!r}, "
            f"levitation.discs_per_container = {lev.discs_per_container!r}, levitation.field_cooling_height_m = "
            f"{lev.field_cooling_height_m!r}, levitation.decay_length_m = {lev.decay_length_m!r}",
            field="levitation.field_factor")


def check_profiles(config: CatapultConfig, motor: MotorProfile, uav: TableSpec | None, uav_thrust_N: float) -> None:
    """Reject a thrust table beyond the motor's limit and a UAV thrust beyond the UAV's.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    motor : MotorProfile
        What drives the motor in the powered section.
    uav : TableSpec or None
        A UAV thrust table in time, or None.
    uav_thrust_N : float
        Constant UAV thrust [N] (without a table).
    """
    limit = config.motor.max_force_N
    if isinstance(motor, TableSpec) and motor.quantity is Quantity.THRUST:
        for i, value in enumerate(motor.values):
            if abs(value) > limit:
                raise InputRejected(f"profile values[{i}] = {value!r} N: expected |thrust| <= motor.max_force_N = "
                                    f"{limit!r} N", field="motor.max_force_N")
    top = config.uav.max_thrust_N
    if uav is not None:
        if uav.axis is not Axis.TIME or uav.quantity is not Quantity.THRUST:
            raise InputRejected(f"UAV thrust profile axis = {uav.axis.value!r}, quantity = {uav.quantity.value!r}: "
                                "expected axis 'time_s' and quantity 'thrust_N'", field="launch.uav_thrust_N")
        values = dict(enumerate(uav.values))
    else:
        values = {None: uav_thrust_N}
    for i, value in values.items():
        if not 0.0 <= value <= top:
            where = "UAV thrust" if i is None else f"UAV thrust profile values[{i}]"
            raise InputRejected(f"{where} = {value!r} N: expected a value in [0, uav.max_thrust_N = {top!r}] N",
                                field="launch.uav_thrust_N")


@dataclass(frozen=True)
class BrakingEstimate:
    """Point-mass estimate of the braking (see the module docstring).

    Attributes
    ----------
    entry_speed_mps : float
        Speed entering the braking section [m/s] (the release speed for a release at its start).
    deceleration_mps2 : float
        Deceleration of the cart alone in the braking section [m/s^2].
    distance_m : float
        Braking distance needed [m] (infinite without deceleration).
    """

    entry_speed_mps: float
    deceleration_mps2: float
    distance_m: float


def _point_mass_speed(config: CatapultConfig, motor: MotorProfile, acceleration_mps2: float,
                      uav_thrust_N: float, uav: TableSpec | None, horizon_s: float) -> float:
    """Speed of a point mass (cart + UAV) at the end of the powered section, or at the release speed.

    Along the rails: ``m dv/dt = F + T - m g sin(theta_m/f)``, with the motor thrust ``F`` clipped to its
    limit, or the commanded acceleration where the clipped motor can give it; semi-implicit Euler steps of
    1 ms (closed form for a constant acceleration and a constant UAV thrust).
    """
    pair = PointMassLaunch.from_config(config, uav_thrust_N=uav_thrust_N)
    length = config.track.powered_length_m
    release_speed = config.launch.release_speed_mps if config.launch.release is ReleaseMode.SPEED else math.inf

    def acceleration(t: float, s: float) -> float:
        thrust_uav = uav_thrust_N if uav is None else float(np.interp(t, uav.knots, uav.values))
        saturated = pair.saturated_acceleration(thrust_uav)
        if isinstance(motor, ConstantAcceleration):
            return min(acceleration_mps2, saturated)
        value = float(np.interp(t if motor.axis is Axis.TIME else s, motor.knots, motor.values))
        if motor.quantity is Quantity.ACCELERATION:
            return min(value, saturated)
        return pair.acceleration_of(value, thrust_uav)

    if isinstance(motor, ConstantAcceleration) and uav is None:
        return min(math.sqrt(2.0 * max(acceleration(0.0, 0.0), 0.0) * length), release_speed)
    t = s = v = top = 0.0
    while s < length and v < release_speed and t < horizon_s and v >= 0.0:
        v += acceleration(t, s) * _ESTIMATE_STEP_S
        s += v * _ESTIMATE_STEP_S
        t += _ESTIMATE_STEP_S
        top = max(top, v)
    return min(top, release_speed)


def braking_estimate(config: CatapultConfig, motor: MotorProfile, *, acceleration_mps2: float,
                     uav_thrust_N: float, uav: TableSpec | None = None, horizon_s: float = 30.0) -> BrakingEstimate:
    """Estimate the speed entering the braking section and the distance the cart needs to stop.

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    motor : MotorProfile
        What drives the motor in the powered section.
    acceleration_mps2 : float
        Commanded constant acceleration [m/s^2].
    uav_thrust_N : float
        Constant UAV thrust [N].
    uav : TableSpec, optional
        A UAV thrust table in time instead.
    horizon_s : float
        Longest time of the estimate [s].
    """
    speed = _point_mass_speed(config, motor, acceleration_mps2, uav_thrust_N, uav, horizon_s)
    decel = PointMassLaunch.from_config(config).cart_braking_deceleration(config.launch.brake_force_N)
    distance = speed**2 / (2.0 * decel) if decel > 0.0 else math.inf
    return BrakingEstimate(speed, decel, distance)


def check_launch(config: CatapultConfig, motor: MotorProfile, *, acceleration_mps2: float, uav_thrust_N: float,
                 uav: TableSpec | None = None, horizon_s: float = 30.0, brake: BrakeSpec | None = None
                 ) -> BrakingEstimate | None:
    """All checks before integrating; returns the braking estimate (None with a braking schedule).

    Parameters
    ----------
    config : CatapultConfig
        The catapult configuration.
    motor : MotorProfile
        What drives the motor in the powered section.
    acceleration_mps2 : float
        Commanded constant acceleration [m/s^2].
    uav_thrust_N : float
        Constant UAV thrust [N].
    uav : TableSpec, optional
        A UAV thrust table in time instead.
    horizon_s : float
        Longest time of the estimate [s].
    brake : BrakeSpec, optional
        The profile's braking schedule, instead of ``launch.brake_force_N``.
    """
    check_levitation(config)
    check_profiles(config, motor, uav, uav_thrust_N)
    if brake is not None:
        top = config.motor.max_brake_force_N
        for i, force in enumerate(brake.brake_force_N):
            if force > top:
                raise InputRejected(f"profile braking.brake_force_N[{i}] = {force!r} N: expected a braking force "
                                    f"<= motor.max_brake_force_N = {top!r} N", field="motor.max_brake_force_N")
        return None
    estimate = braking_estimate(config, motor, acceleration_mps2=acceleration_mps2, uav_thrust_N=uav_thrust_N,
                                uav=uav, horizon_s=horizon_s)
    length = config.track.braking_length_m
    if estimate.distance_m > length:
        launch, cart = config.launch, config.cart
        raise InputRejected(
            f"the track is too short to brake the cart: entry speed estimate {estimate.entry_speed_mps:.6g} m/s "
            f"needs {estimate.distance_m:.6g} m at a deceleration of {estimate.deceleration_mps2:.6g} m/s^2 "
            f"(launch.brake_force_N = {launch.brake_force_N!r} N on cart.mass_kg = {cart.mass_kg!r} kg, "
            f"track.base_inclination_rad = {config.track.base_inclination_rad!r}), expected at most "
            f"track.braking_length_m = {length!r} m",
            field="track.braking_length_m")
    return estimate
