"""Analytic upper bound on the release speed the motor can reach (checked before any NLP is built).

The cart and the UAV (mass ``m = cart.mass_kg + uav.mass_kg``) are a point mass pushed along the rails by
the largest motor force the limits allow, ``min(F_max, P_max / v)`` (``motor.max_force_N``, and the bound
``F v <= motor.max_power_W`` of the optimiser), plus the forces that can only help: the UAV's propeller
``launch.uav_thrust_N`` and, on a base sloping down, the along-track part of gravity. With the distance
``x`` along the rails as the independent variable, ``m v dv/dx = min(F_max, P_max / v) + T``:

* constant force up to ``v* = P_max / F_max``: ``x(v) = m v^2 / (2 (F_max + T))``;
* constant power beyond: ``dx = m v^2 dv / (P_max + T v)``; without ``T`` this is the cube law
  ``v^3 = v*^3 + 3 P_max (x - x*) / m``, with it ``x - x* = m / (P_max r^3) [phi(r v) - phi(r v*)]``,
  ``r = T / P_max``, ``phi(u) = u^2/2 - u + ln(1 + u)`` (its series ``u^3/3 - u^4/4 + ...`` for small ``u``).

The speed at ``x = track.powered_length_m`` is the bound: the cube law in closed form, or the closed-form
``x(v)`` inverted by bisection when ``T > 0``. Nothing is subtracted (drag, a climbing slope, the pitch
dynamics, the gaps, the hook, the slew rate only lower the speed), so it is an upper bound: a target above it
is infeasible for every transcription and solver.
"""

from __future__ import annotations

import math

from catapult.parameters import CatapultConfig

__all__ = ["distance_to_reach", "reachable_speed_bound"]

_SERIES_BELOW = 0.1
_SERIES_TERMS = 24


def _phi(u: float) -> float:
    """``u^2/2 - u + ln(1 + u)``, by its alternating series ``sum_{n>=3} (-1)^(n+1) u^n / n`` when ``u`` is small."""
    if u >= _SERIES_BELOW:
        return 0.5 * u * u - u + math.log1p(u)
    return sum((-1.0) ** (n + 1) * u**n / n for n in range(3, 3 + _SERIES_TERMS))


def _forces(config: CatapultConfig) -> tuple[float, float, float, float]:
    """Mass [kg], largest motor force [N], power [W] and the helping force T [N]."""
    mass = config.cart.mass_kg + config.uav.mass_kg
    downhill = -mass * config.environment.gravity_mps2 * math.sin(config.track.base_inclination_rad)
    helping = config.launch.uav_thrust_N + max(0.0, downhill)
    return mass, config.motor.max_force_N, config.motor.max_power_W, helping


def distance_to_reach(config: CatapultConfig, speed_mps: float) -> float:
    """Shortest distance along the rails [m] in which the point mass of the bound reaches ``speed_mps`` [m/s].

    Parameters
    ----------
    config : CatapultConfig
        Masses, motor limits, UAV thrust, base inclination.
    speed_mps : float
        The speed [m/s], >= 0.
    """
    mass, force, power, helping = _forces(config)
    v_star = power / force
    v1 = min(speed_mps, v_star)
    distance = mass * v1 * v1 / (2.0 * (force + helping))
    if speed_mps <= v_star:
        return distance
    if helping == 0.0:
        return distance + mass * (speed_mps**3 - v_star**3) / (3.0 * power)
    r = helping / power
    return distance + mass / (power * r**3) * (_phi(r * speed_mps) - _phi(r * v_star))


def reachable_speed_bound(config: CatapultConfig | None = None) -> float:
    """Upper bound on the release speed [m/s] over ``track.powered_length_m`` with ``F_max`` and ``P_max``.

    See the module docstring for the model and why it is an upper bound.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).

    Returns
    -------
    float
        The speed of the point mass at the end of the powered length [m/s].
    """
    config = CatapultConfig() if config is None else config
    mass, force, power, helping = _forces(config)
    length = config.track.powered_length_m
    v_star = power / force
    x_star = distance_to_reach(config, v_star)
    if length <= x_star:
        return math.sqrt(2.0 * (force + helping) * length / mass)
    if helping == 0.0:
        return (v_star**3 + 3.0 * power * (length - x_star) / mass) ** (1.0 / 3.0)
    lo, hi = v_star, 2.0 * v_star
    while distance_to_reach(config, hi) < length:
        lo, hi = hi, 2.0 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if distance_to_reach(config, mid) < length:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
