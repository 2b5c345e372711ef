"""The launch as a point mass on the rails: one model for the bound, the pre-checks, the scaling and the guess.

The cart and the UAV (mass ``m = cart.mass_kg + uav.mass_kg``) move along the rails ``x_m`` as one point,
pushed by the motor and the UAV's propeller, with the along-track part of gravity ``g_x = -g sin(theta_m/f)``
(it helps on a base sloping down). No drag, no pitch dynamics, no gaps: every effect left out only lowers
the speed. :class:`PointMassLaunch` holds the numbers of a configuration and answers:

* the constant acceleration that reaches a speed over a length, ``a = v^2 / (2 L)``, its duration ``v / a``
  and the pair's force ``m a`` (the optimiser's scaling and initial guess, the paper's constant acceleration
  of section 8);
* the cart's braking deceleration after release, ``B / m_cart - g_x`` (the simulator's braking check);
* the largest acceleration the motor can give, ``(F_max + T) / m + g_x`` (the simulator's release estimate);
* an upper bound on the release speed the motor can reach (checked before any NLP is built), below.

Reachable speed: pushed by the largest motor force the limits allow, ``min(F_max, P_max / v)``
(``motor.max_force_N``, and the bound ``F v <= motor.max_power_W`` of the optimiser), plus the forces that
can only help: the UAV's propeller ``launch.uav_thrust_N`` and, on a base sloping down, the along-track
part of gravity. With the distance ``x`` along the rails as the independent variable,
``m v dv/dx = min(F_max, P_max / v) + T``:

* constant force up to ``v* = P_max / F_max``: ``x(v) = m v^2 / (2 (F_max + T))``;
* constant power beyond: ``dx = m v^2 dv / (P_max + T v)``; without ``T`` this is the cube law
  ``v^3 = v*^3 + 3 P_max (x - x*) / m``, with it ``x - x* = m / (P_max r^3) [phi(r v) - phi(r v*)]``,
  ``r = T / P_max``, ``phi(u) = u^2/2 - u + ln(1 + u)`` (its series ``u^3/3 - u^4/4 + ...`` for small ``u``).

The speed at ``x = track.powered_length_m`` is the bound: the cube law in closed form, or the closed-form
``x(v)`` inverted by bisection when ``T > 0``. Nothing is subtracted (drag, a climbing slope, the pitch
dynamics, the gaps, the hook, the slew rate only lower the speed), so it is an upper bound: a target above it
is infeasible for every transcription and solver.

Stoppable speed (the launch with its braking phase, :func:`stoppable_speed_bound`): after the release at ``x_r``
with speed ``v`` the cart alone (``m_c = cart.mass_kg``) must stop by the end of the braking section,
``x_r + s_b(v) <= L_p + L_b`` (``track.powered_length_m + track.braking_length_m``), with ``x_r <= L_p``. The
release is no earlier than the motor's limits allow, ``x_r >= x(v)`` above, and the braking distance is no
shorter than under the brake's force limit ``B_max = motor.max_brake_force_N`` throughout,
``s_b(v) >= m_c v^2 / (2 (B_max - m_c g_x))`` (the constant deceleration ``B_max / m_c - g_x``, gravity
along the rails hindering the brake on a base sloping down). Assumptions: the brake and gravity are the only
along-track forces on the cart after the release (the levitation forces are normal to uniform rails; no
drag, which would only shorten the braking), and the brake acts along the rails (a pitched cart brakes with
``B cos(theta) <= B``). Both distances grow with ``v``, so the largest ``v`` with ``x(v) + s_b(v) <= L_p + L_b``
(bisection), capped by the reachable speed, is an upper bound. It leaves out the gaps: the brake's pitching
of the cart, which binds on the default catapult above 20 m/s (``benchmarks/README.md``), only lowers it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from catapult.model.parameters import CatapultConfig

__all__ = ["PointMassLaunch", "distance_to_reach", "reachable_speed_bound", "stoppable_speed_bound"]

_SERIES_BELOW = 0.1
_SERIES_TERMS = 24


def _phi(u: float) -> float:
    """``u^2/2 - u + ln(1 + u)``, by its alternating series ``sum_{n>=3} (-1)^(n+1) u^n / n`` when ``u`` is small."""
    if u >= _SERIES_BELOW:
        return 0.5 * u * u - u + math.log1p(u)
    return sum((-1.0) ** (n + 1) * u**n / n for n in range(3, 3 + _SERIES_TERMS))


def _bisect(holds: Callable[[float], bool], lo: float, hi: float) -> tuple[float, float]:
    """Bisection of ``[lo, hi]`` (``holds(lo)`` true, ``holds(hi)`` false, one change between) to adjacent floats."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if holds(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


@dataclass(frozen=True)
class PointMassLaunch:
    """The numbers of the point-mass launch (see the module docstring).

    Attributes
    ----------
    mass_kg : float
        Cart and UAV [kg].
    cart_mass_kg : float
        The cart alone, after release [kg].
    gravity_along_mps2 : float
        Along-track part of gravity, ``-g sin(theta_m/f)`` [m/s^2] (positive on a base sloping down).
    max_force_N, max_power_W : float
        Motor limits [N, W].
    uav_thrust_N : float
        UAV propeller thrust during the launch [N].
    """

    mass_kg: float
    cart_mass_kg: float
    gravity_along_mps2: float
    max_force_N: float
    max_power_W: float
    uav_thrust_N: float

    @classmethod
    def from_config(cls, config: CatapultConfig, *, uav_thrust_N: float | None = None) -> PointMassLaunch:
        """The point mass of ``config``.

        Parameters
        ----------
        config : CatapultConfig
            Masses, gravity, base inclination, motor limits, UAV thrust.
        uav_thrust_N : float, optional
            Replaces ``launch.uav_thrust_N`` [N].
        """
        return cls(
            mass_kg=config.cart.mass_kg + config.uav.mass_kg,
            cart_mass_kg=config.cart.mass_kg,
            gravity_along_mps2=-config.environment.gravity_mps2 * math.sin(config.track.base_inclination_rad),
            max_force_N=config.motor.max_force_N,
            max_power_W=config.motor.max_power_W,
            uav_thrust_N=config.launch.uav_thrust_N if uav_thrust_N is None else float(uav_thrust_N),
        )

    @property
    def helping_force_N(self) -> float:
        """Forces that can only help the motor [N]: the UAV's thrust and gravity on a base sloping down."""
        return self.uav_thrust_N + max(0.0, self.mass_kg * self.gravity_along_mps2)

    @staticmethod
    def constant_acceleration(speed_mps: float, length_m: float) -> float:
        """The constant acceleration that reaches ``speed_mps`` from rest over ``length_m``: ``v^2 / (2 L)``.

        Parameters
        ----------
        speed_mps : float
            The speed to reach [m/s].
        length_m : float
            The distance [m], > 0.
        """
        return speed_mps * speed_mps / (2.0 * length_m)

    def saturated_acceleration(self, uav_thrust_N: float) -> float:
        """The largest acceleration with the motor at its force limit, ``(F_max + T) / m + g_x`` [m/s^2].

        Parameters
        ----------
        uav_thrust_N : float
            UAV thrust at that moment [N].
        """
        return (self.max_force_N + uav_thrust_N) / self.mass_kg + self.gravity_along_mps2

    def acceleration_of(self, thrust_N: float, uav_thrust_N: float) -> float:
        """Acceleration of the pair under a motor thrust clipped to ``+-F_max`` [m/s^2].

        Parameters
        ----------
        thrust_N : float
            Commanded motor thrust [N].
        uav_thrust_N : float
            UAV thrust [N].
        """
        clipped = max(-self.max_force_N, min(self.max_force_N, thrust_N))
        return (clipped + uav_thrust_N) / self.mass_kg + self.gravity_along_mps2

    def cart_braking_deceleration(self, brake_force_N: float) -> float:
        """Deceleration of the cart alone under a braking force, ``B / m_cart - g_x`` [m/s^2].

        Parameters
        ----------
        brake_force_N : float
            Braking force [N], >= 0.
        """
        return brake_force_N / self.cart_mass_kg - self.gravity_along_mps2

    def distance_to_reach(self, speed_mps: float) -> float:
        """Shortest distance along the rails [m] in which the motor's limits reach ``speed_mps`` [m/s].

        Parameters
        ----------
        speed_mps : float
            The speed [m/s], >= 0.
        """
        mass, force, power, helping = self.mass_kg, self.max_force_N, self.max_power_W, self.helping_force_N
        v_star = power / force
        v1 = min(speed_mps, v_star)
        distance = mass * v1 * v1 / (2.0 * (force + helping))
        if speed_mps <= v_star:
            return distance
        if helping == 0.0:
            return distance + mass * (speed_mps**3 - v_star**3) / (3.0 * power)
        r = helping / power
        return distance + mass / (power * r**3) * (_phi(r * speed_mps) - _phi(r * v_star))

    def braking_distance(self, speed_mps: float, brake_force_N: float) -> float:
        """Shortest distance [m] in which ``brake_force_N`` [N] stops the cart alone from ``speed_mps`` [m/s]:
        ``v^2 / (2 d)`` with ``d`` :meth:`cart_braking_deceleration` (infinite when ``d <= 0``: gravity along a
        base sloping down beats the brake).

        Parameters
        ----------
        speed_mps : float
            Speed at the release [m/s].
        brake_force_N : float
            The largest braking force [N].
        """
        decel = self.cart_braking_deceleration(brake_force_N)
        if decel <= 0.0:
            return math.inf
        return speed_mps * speed_mps / (2.0 * decel)

    def stoppable_speed(self, powered_length_m: float, braking_length_m: float, brake_force_N: float) -> float:
        """Upper bound on the release speed [m/s] of a launch that stops by the end of the braking section (module
        docstring): the largest ``v`` with ``x(v) + s_b(v) <= L_p + L_b``, at most :meth:`reachable_speed`.

        Parameters
        ----------
        powered_length_m, braking_length_m : float
            The powered section and the braking section after it [m].
        brake_force_N : float
            The brake's force limit [N].
        """
        top = self.reachable_speed(powered_length_m)
        track = powered_length_m + braking_length_m

        def room(v: float) -> float:  # track left after the release and the braking (increasing in v)
            return track - self.distance_to_reach(v) - self.braking_distance(v, brake_force_N)

        if room(top) >= 0.0:
            return top
        if math.isinf(self.braking_distance(0.0, brake_force_N)):
            return 0.0
        return _bisect(lambda v: room(v) >= 0.0, 0.0, top)[0]

    def reachable_speed(self, length_m: float) -> float:
        """Upper bound on the speed [m/s] after ``length_m`` with ``F_max`` and ``P_max`` (module docstring).

        Parameters
        ----------
        length_m : float
            The powered length [m].
        """
        mass, force, power, helping = self.mass_kg, self.max_force_N, self.max_power_W, self.helping_force_N
        v_star = power / force
        x_star = self.distance_to_reach(v_star)
        if length_m <= x_star:
            return math.sqrt(2.0 * (force + helping) * length_m / mass)
        if helping == 0.0:
            return (v_star**3 + 3.0 * power * (length_m - x_star) / mass) ** (1.0 / 3.0)
        lo, hi = v_star, 2.0 * v_star
        while self.distance_to_reach(hi) < length_m:
            lo, hi = hi, 2.0 * hi
        lo, hi = _bisect(lambda v: self.distance_to_reach(v) < length_m, lo, hi)
        return 0.5 * (lo + hi)


def distance_to_reach(config: CatapultConfig, speed_mps: float) -> float:
    """Shortest distance along the rails [m] in which the point mass of the bound reaches ``speed_mps`` [m/s].

    Parameters
    ----------
    config : CatapultConfig
        Masses, motor limits, UAV thrust, base inclination.
    speed_mps : float
        The speed [m/s], >= 0.
    """
    return PointMassLaunch.from_config(config).distance_to_reach(speed_mps)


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
    return PointMassLaunch.from_config(config).reachable_speed(config.track.powered_length_m)


def stoppable_speed_bound(config: CatapultConfig | None = None) -> float:
    """Upper bound on the release speed [m/s] of a launch with its braking phase: released within
    ``track.powered_length_m`` under ``F_max`` and ``P_max``, then stopped by ``motor.max_brake_force_N`` within
    the track left (``track.braking_length_m`` after the powered section).

    See the module docstring for the model, its assumptions and why it is an upper bound; it is never above
    :func:`reachable_speed_bound`, and 0 m/s when the brake cannot stop the cart at all.

    Parameters
    ----------
    config : CatapultConfig, optional
        Masses, motor and brake limits, base inclination, the two track lengths (the defaults when omitted).
    """
    config = CatapultConfig() if config is None else config
    track = config.track
    return PointMassLaunch.from_config(config).stoppable_speed(track.powered_length_m, track.braking_length_m,
                                                                config.motor.max_brake_force_N)
