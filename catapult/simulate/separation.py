"""Separation after the release: does the UAV clear the cart?

After the release the cart and the UAV are integrated as two bodies (:mod:`catapult.simulate.launch`); the
braking cart falls back under the UAV, which sinks while its wing builds up lift. This module measures, at
every sample of the UAV's flight, the clearance between two documented outlines:

* the UAV's lower outline (axes c, ``z_c`` down from its centre of mass), two segments:

  - the keel line of its fuselage pod, from ``x_c = uav.underside_rear_x_m`` to ``uav.underside_front_x_m``
    at ``z_c = uav.underside_z_m``, sampled at :data:`KEEL_POINTS` evenly spaced points;
  - the underside of the tail boom and the horizontal tail on it, from the pod's rear end
    (``uav.underside_rear_x_m``) back to the elevator's trailing edge ``uav.tail_rear_x_m`` at
    ``z_c = uav.tail_z_m``, sampled at :data:`TAIL_POINTS` points (the tail is the point farthest behind the
    centre of mass, so the nose-up pitch after the release lowers it the most); nothing else of the UAV
    (its wing, its propeller) is in the outline, assumed above these two (``uav.tail_z_m``'s source);

* the cart's top: the deck rectangle ``|x_s| <= cart.deck_half_length_m``, ``|y_s| <= cart.deck_half_width_m``
  in the plane ``z_s = cart.deck_z_m`` (frame s of the cart).

The clearance of an outline point is its height above the deck plane (in s, z down) when it lies over the
deck, and its distance to the deck's nearest edge otherwise; the clearance of the pair is the smallest over the
outline. It is zero or negative when they touch: a physics failure of the launch (``uav_outcome``
``"cart_contact"``, exit 1), reported with the time and the clearance. The first touch is located by
bisection (to 1e-9 s) on the trajectories interpolated linearly between their samples (1 ms apart by
default); after the cart stops it is held at its last state.

Positions are in frame f, angles of both bodies relative to frame m (the contract's state): a body's rotation from f is
``R(phi, theta, psi) R_m/f`` with ``R`` of (5.5) and ``R_m/f`` the same matrix of the base angles.

NumPy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from catapult.contract.model import STATE
from catapult.model.parameters import CatapultConfig

__all__ = ["KEEL_POINTS", "TAIL_POINTS", "Separation", "clearance", "outline", "separation"]

#: Points of the keel line where the clearance is measured (2.3 cm apart for the default 0.55 m keel).
KEEL_POINTS = 25
#: Points of the tail boom's underside where the clearance is measured (2.2 cm apart for the default 0.51 m).
TAIL_POINTS = 24
#: Rows of :func:`outline` that end its two segments: the extreme ``x_s`` of the outline lie among them.
_ENDS = np.array([0, KEEL_POINTS - 1, KEEL_POINTS, KEEL_POINTS + TAIL_POINTS - 1])
_ANGLES, _POSITION = STATE.span("phi", "psi"), STATE.span("x_f", "z_f")
#: Bisection tolerance of the first touch [s].
_TIME_TOL_S = 1e-9


def _rotation(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """(5.5): ``v_body = R v_reference``, stacked over the leading axis, shape ``(n, 3, 3)``."""
    cf, sf, ct, st, cp, sp = (np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi))
    return np.stack([
        np.stack([ct * cp, ct * sp, -st], axis=-1),
        np.stack([sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct], axis=-1),
        np.stack([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct], axis=-1),
    ], axis=-2)


@lru_cache(maxsize=16)
def _base_rotation(bank_rad: float, inclination_rad: float) -> np.ndarray:
    """``R_m/f``: (5.5) of the base angles (read-only)."""
    base = _rotation(np.array(bank_rad), np.array(inclination_rad), np.array(0.0))
    base.flags.writeable = False
    return base


def outline(config: CatapultConfig) -> np.ndarray:
    """The UAV's lower outline: the points ``(x_c, z_c)`` [m] of its plane of symmetry where the clearance is
    measured, relative to its centre of mass in axes c (z down; see the module docstring).

    Parameters
    ----------
    config : CatapultConfig
        Gives the keel line (``uav.underside_*``) and the tail (``uav.tail_*``).

    Returns
    -------
    numpy.ndarray, shape (KEEL_POINTS + TAIL_POINTS, 2)
        The keel line from its rear to its front end, then the tail boom's underside from the pod's rear end
        to the elevator's trailing edge.
    """
    uav = config.uav
    keel = np.linspace(uav.underside_rear_x_m, uav.underside_front_x_m, KEEL_POINTS)
    tail = np.linspace(uav.underside_rear_x_m, uav.tail_rear_x_m, TAIL_POINTS)
    return np.vstack([np.column_stack([keel, np.full(KEEL_POINTS, uav.underside_z_m)]),
                      np.column_stack([tail, np.full(TAIL_POINTS, uav.tail_z_m)])])


def clearance(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray) -> np.ndarray:
    """Clearance [m] between the UAV's lower outline (keel line and tail) and the cart's deck, at each pair
    of states.

    Parameters
    ----------
    config : CatapultConfig
        Gives the outlines and the base angles.
    cart_x, uav_x : numpy.ndarray, shape (n, 12)
        States of the cart alone (pole at its centre of mass) and of the UAV (pole at its centre of mass).

    Returns
    -------
    numpy.ndarray, shape (n,)
        Smallest clearance over the outline (zero or negative: touching).
    """
    origin, axes = _uav_axes_in_s(config, np.atleast_2d(cart_x), np.atleast_2d(uav_x))
    return _distances(config, origin, axes, outline(config))


def _uav_axes_in_s(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The UAV's centre of mass and its axes ``x_c``, ``z_c`` in the cart's frame s, relative to the cart's
    centre of mass: an outline point ``(x, z)`` is at ``origin + axes @ (x, z)`` (``origin`` of shape (n, 3),
    ``axes`` of shape (n, 3, 2))."""
    track = config.track
    base = _base_rotation(float(track.base_bank_rad), float(track.base_inclination_rad))
    r_cart = np.einsum("nij,jk->nik", _rotation(*cart_x[:, _ANGLES].T), base)  # R_s/f
    r_uav = np.einsum("nij,jk->nik", _rotation(*uav_x[:, _ANGLES].T), base)  # R_c/f
    # A point (x, 0, z) in c is, in f, p_uav + x e_x + z e_z with e_x, e_z the first and third rows of R_c/f;
    # in s, relative to the cart's centre: R_s/f (p_uav - p_cart) + x R_s/f e_x + z R_s/f e_z.
    origin = np.einsum("nij,nj->ni", r_cart, uav_x[:, _POSITION] - cart_x[:, _POSITION])
    return origin, np.einsum("nij,nkj->nik", r_cart, r_uav[:, [0, 2], :])


def _distances(config: CatapultConfig, origin: np.ndarray, axes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The clearance of each placement of the outline ``points`` (see :func:`clearance`)."""
    cart = config.cart
    outline_s = origin[:, :, None] + axes @ points.T  # (n, 3, k)
    dx = np.maximum(np.abs(outline_s[:, 0]) - cart.deck_half_length_m, 0.0)
    dy = np.maximum(np.abs(outline_s[:, 1]) - cart.deck_half_width_m, 0.0)
    above = cart.deck_z_m - outline_s[:, 2]  # z_s down: positive above the deck plane
    over = (dx == 0.0) & (dy == 0.0)
    distance = np.where(over, above, np.sqrt(dx * dx + dy * dy + np.maximum(above, 0.0) ** 2))
    return np.min(distance, axis=1)


def _lower_bound(config: CatapultConfig, origin: np.ndarray, axes: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """How far each placement of the outline lies beyond the deck's ends along x_s, from the end points
    ``ends`` of its segments (``x_s`` is linear along a segment, so its extremes are among them): where
    positive, a lower bound of its clearance (no point is over the deck, and each is at least that far from
    it); 0 where some point may be over the deck (the clearance must then be evaluated; it may be negative)."""
    x_s = origin[:, 0, None] + axes[:, 0, :] @ ends.T  # (n, len(ends))
    lo, hi = np.min(x_s, axis=1), np.max(x_s, axis=1)
    nearest = np.where(lo * hi <= 0.0, 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    return np.maximum(nearest - config.cart.deck_half_length_m, 0.0)


def _far_bound(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray) -> np.ndarray:
    """A lower bound of each sample's clearance from the two centres of mass and the cart's axis ``x_s`` alone
    (no outline): where positive, every outline point lies beyond the same end of the deck by at least that.

    An outline point is within ``r`` of the UAV's centre of mass (``r`` the largest of its segments' end
    points' distances: the distance is convex along a segment), so its ``x_s`` differs from that of the centre
    of mass by at most ``r``, and that of the centre of mass is ``e_x . (p_uav - p_cart)`` with ``e_x`` the
    cart's axis ``x_s`` in f (the first row of ``R_s/f``, which depends on ``theta`` and ``psi`` only).
    """
    track = config.track
    base = _base_rotation(float(track.base_bank_rad), float(track.base_inclination_rad))
    theta, psi = cart_x[:, STATE.index("theta")], cart_x[:, STATE.index("psi")]
    e_x = np.column_stack([np.cos(theta) * np.cos(psi), np.cos(theta) * np.sin(psi), -np.sin(theta)]) @ base
    along = np.einsum("ni,ni->n", e_x, uav_x[:, _POSITION] - cart_x[:, _POSITION])
    reach = float(np.max(np.hypot(*outline(config)[_ENDS].T)))
    return np.maximum(np.abs(along) - reach - config.cart.deck_half_length_m, 0.0)


def _clearance_where_it_matters(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray) -> np.ndarray:
    """:func:`clearance` at every sample where it can be the smallest or non-positive; elsewhere a lower bound
    that is larger than the smallest clearance (so the minimum, its time and every touch are exact).

    Three levels, each evaluated only where the one before cannot settle it: :func:`_far_bound` (centres of
    mass), :func:`_lower_bound` (the outline's end points), :func:`_distances` (exact).
    """
    points = outline(config)
    values = _far_bound(config, cart_x, uav_x)
    refined = np.zeros(values.size, dtype=bool)  # the outline's end points looked at
    exact = np.zeros(values.size, dtype=bool)

    def refine(rows: np.ndarray, best: float) -> None:
        origin, axes = _uav_axes_in_s(config, cart_x[rows], uav_x[rows])
        bound = np.maximum(values[rows], _lower_bound(config, origin, axes, points[_ENDS]))
        pick = (bound <= best) | (bound <= 0.0)  # could be the smallest, or touching
        values[rows], refined[rows] = bound, True
        values[rows[pick]], exact[rows[pick]] = _distances(config, origin[pick], axes[pick], points), True

    # First every sample that may touch (and, if there is none, the likeliest minimum), all exact; then the
    # samples whose bound is not above the smallest exact value so far (it only decreases, so a sample
    # refined once and left inexact never needs another look).
    rows = np.flatnonzero(values <= 0.0)
    refine(rows if rows.size else np.array([int(np.argmin(values))]), np.inf)
    while (todo := np.flatnonzero(~refined & (values <= values[exact].min()))).size:
        refine(todo, float(values[exact].min()))
    return values


@dataclass(frozen=True)
class Separation:
    """Clearance between the UAV and the cart after the release.

    Attributes
    ----------
    min_clearance_m : float
        Smallest clearance over the UAV's flight [m] (negative: the outlines overlap).
    min_time_s : float
        When it occurs [s].
    contact_time_s : float or None
        The first touch (clearance 0), located to 1e-9 s; None when they never touch.
    """

    min_clearance_m: float
    min_time_s: float
    contact_time_s: float | None

    @property
    def touched(self) -> bool:
        """The UAV touched the cart."""
        return self.contact_time_s is not None

    def report(self) -> str:
        """One line for error reports."""
        if self.contact_time_s is None:
            return f"the UAV clears the cart by {self.min_clearance_m * 1e3:.4g} mm (at t = {self.min_time_s:.6f} s)"
        depth = -self.min_clearance_m
        where = (f"its outline reaches {depth * 1e3:.4g} mm into the deck" if depth > 0
                 else f"its outline comes within {self.min_clearance_m * 1e3:.4g} mm of the deck")
        return (f"the UAV touches the cart at t = {self.contact_time_s:.9f} s: {where} (at t = "
                f"{self.min_time_s:.6f} s)")


def _interpolate(t: np.ndarray, x: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Linear interpolation of every state, held at the ends."""
    return np.column_stack([np.interp(times, t, x[:, k]) for k in range(x.shape[1])])


def separation(config: CatapultConfig, cart_t: np.ndarray, cart_x: np.ndarray, uav_t: np.ndarray,
               uav_x: np.ndarray) -> Separation:
    """The :class:`Separation` of a launch from the cart's and the UAV's samples after the release.

    Parameters
    ----------
    config : CatapultConfig
        The catapult.
    cart_t, cart_x : numpy.ndarray
        Times [s] (increasing, repeats allowed) and states (n, 12) of the cart alone.
    uav_t, uav_x : numpy.ndarray
        The same for the UAV.

    Raises
    ------
    ValueError
        A time or a state that is not finite (which sample).
    """
    cart_t, uav_t = np.asarray(cart_t, dtype=float), np.asarray(uav_t, dtype=float)
    cart_x, uav_x = np.asarray(cart_x, dtype=float), np.asarray(uav_x, dtype=float)
    for name, t, x in (("cart", cart_t, cart_x), ("uav", uav_t, uav_x)):
        bad = np.flatnonzero(~(np.isfinite(t) & np.all(np.isfinite(x), axis=1)))
        if bad.size:
            raise ValueError(f"{name}_x: {bad.size} non-finite sample(s), the first at index {bad[0]} "
                             f"(t = {t[bad[0]]!r}): expected finite times and states")
    values = _clearance_where_it_matters(config, _interpolate(cart_t, cart_x, uav_t), uav_x)
    k = int(np.argmin(values))
    touching = np.flatnonzero(values <= 0.0)
    if touching.size == 0:
        return Separation(float(values[k]), float(uav_t[k]), None)
    first = int(touching[0])
    if first == 0:
        return Separation(float(values[k]), float(uav_t[k]), float(uav_t[0]))

    def at(time: float) -> float:
        return float(clearance(config, _interpolate(cart_t, cart_x, np.array([time])),
                               _interpolate(uav_t, uav_x, np.array([time])))[0])

    lo, hi = float(uav_t[first - 1]), float(uav_t[first])
    while hi - lo > _TIME_TOL_S:
        mid = 0.5 * (lo + hi)
        if at(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return Separation(float(values[k]), float(uav_t[k]), hi if math.isfinite(hi) else None)
