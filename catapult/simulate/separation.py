"""Separation after the release: does the UAV clear the cart?

After the release the cart and the UAV are integrated as two bodies (:mod:`catapult.simulate.launch`); the
braking cart falls back under the UAV, which sinks while its wing builds up lift. This module measures, at
every sample of the UAV's flight, the clearance between two documented outlines:

* the UAV's underside: its keel line, the segment from ``x_c = uav.underside_rear_x_m`` to
  ``uav.underside_front_x_m`` at ``z_c = uav.underside_z_m`` below its centre of mass (axes c), sampled at
  :data:`KEEL_POINTS` evenly spaced points;
* the cart's top: the deck rectangle ``|x_s| <= cart.deck_half_length_m``, ``|y_s| <= cart.deck_half_width_m``
  in the plane ``z_s = cart.deck_z_m`` (frame s of the cart).

The clearance of a keel point is its height above the deck plane (in s, z down) when it lies over the deck,
and its distance to the deck's nearest edge otherwise; the clearance of the pair is the smallest over the
keel. It is zero or negative when they touch: a physics failure of the launch (``uav_outcome``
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

__all__ = ["KEEL_POINTS", "Separation", "clearance", "separation"]

#: Points of the keel line where the clearance is measured (2.3 cm apart for the default 0.55 m keel).
KEEL_POINTS = 25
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


def clearance(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray) -> np.ndarray:
    """Clearance [m] between the UAV's keel line and the cart's deck, at each pair of states.

    Parameters
    ----------
    config : CatapultConfig
        Gives the outlines and the base angles.
    cart_x, uav_x : numpy.ndarray, shape (n, 12)
        States of the cart alone (pole at its centre of mass) and of the UAV (pole at its centre of mass).

    Returns
    -------
    numpy.ndarray, shape (n,)
        Smallest clearance over the keel (zero or negative: touching).
    """
    start, along, xs = _keel_line(config, np.atleast_2d(cart_x), np.atleast_2d(uav_x))
    return _distances(config, start, along, xs)


def _keel_line(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The keel line in the cart's frame s, relative to its centre of mass: ``start + x along`` at the keel
    points ``x`` (``start``, ``along`` of shape (n, 3); ``x`` of shape (k,))."""
    uav, track = config.uav, config.track
    base = _base_rotation(float(track.base_bank_rad), float(track.base_inclination_rad))
    r_cart = np.einsum("nij,jk->nik", _rotation(*cart_x[:, _ANGLES].T), base)  # R_s/f
    r_uav = np.einsum("nij,jk->nik", _rotation(*uav_x[:, _ANGLES].T), base)  # R_c/f
    xs = np.linspace(uav.underside_rear_x_m, uav.underside_front_x_m, KEEL_POINTS)
    # A keel point (x, 0, z_keel) in c is, in f, p_uav + x e_x + z_keel e_z with e_x, e_z the first and third
    # rows of R_c/f; in s, relative to the cart's centre: R_s/f (p_uav - p_cart + z_keel e_z) + x R_s/f e_x.
    offset = uav_x[:, _POSITION] - cart_x[:, _POSITION] + uav.underside_z_m * r_uav[:, 2, :]
    return np.einsum("nij,nj->ni", r_cart, offset), np.einsum("nij,nj->ni", r_cart, r_uav[:, 0, :]), xs


def _distances(config: CatapultConfig, start: np.ndarray, along: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """The clearance of each keel line (see :func:`clearance`)."""
    cart = config.cart
    keel_s = start[:, :, None] + along[:, :, None] * xs  # (n, 3, k)
    dx = np.maximum(np.abs(keel_s[:, 0]) - cart.deck_half_length_m, 0.0)
    dy = np.maximum(np.abs(keel_s[:, 1]) - cart.deck_half_width_m, 0.0)
    above = cart.deck_z_m - keel_s[:, 2]  # z_s down: positive above the deck plane
    over = (dx == 0.0) & (dy == 0.0)
    distance = np.where(over, above, np.sqrt(dx * dx + dy * dy + np.maximum(above, 0.0) ** 2))
    return np.min(distance, axis=1)


def _lower_bound(config: CatapultConfig, start: np.ndarray, along: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """How far each keel line's points lie beyond the deck's ends along x_s: where positive, a lower bound of
    its clearance (no point is over the deck, and each is at least that far from it); 0 where some point may
    be over the deck (the clearance must then be evaluated; it may be negative)."""
    ends = start[:, 0, None] + along[:, 0, None] * xs[[0, -1]]  # x_s of the keel's two end points, (n, 2)
    nearest = np.where(ends[:, 0] * ends[:, 1] <= 0.0, 0.0, np.min(np.abs(ends), axis=1))
    return np.maximum(nearest - config.cart.deck_half_length_m, 0.0)


def _far_bound(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray) -> np.ndarray:
    """A lower bound of each sample's clearance from the two centres of mass and the cart's axis ``x_s`` alone
    (no keel line): where positive, every keel point lies beyond the same end of the deck by at least that.

    A keel point is within ``r`` of the UAV's centre of mass (``r`` the largest of the keel's end points'
    distances), so its ``x_s`` differs from that of the centre of mass by at most ``r``, and that of the centre
    of mass is ``e_x . (p_uav - p_cart)`` with ``e_x`` the cart's axis ``x_s`` in f (the first row of
    ``R_s/f``, which depends on ``theta`` and ``psi`` only).
    """
    uav, track = config.uav, config.track
    base = _base_rotation(float(track.base_bank_rad), float(track.base_inclination_rad))
    theta, psi = cart_x[:, STATE.index("theta")], cart_x[:, STATE.index("psi")]
    e_x = np.column_stack([np.cos(theta) * np.cos(psi), np.cos(theta) * np.sin(psi), -np.sin(theta)]) @ base
    along = np.einsum("ni,ni->n", e_x, uav_x[:, _POSITION] - cart_x[:, _POSITION])
    reach = math.hypot(max(abs(uav.underside_rear_x_m), abs(uav.underside_front_x_m)), uav.underside_z_m)
    return np.maximum(np.abs(along) - reach - config.cart.deck_half_length_m, 0.0)


def _clearance_where_it_matters(config: CatapultConfig, cart_x: np.ndarray, uav_x: np.ndarray) -> np.ndarray:
    """:func:`clearance` at every sample where it can be the smallest or non-positive; elsewhere a lower bound
    that is larger than the smallest clearance (so the minimum, its time and every touch are exact).

    Three levels, each evaluated only where the one before cannot settle it: :func:`_far_bound` (centres of
    mass), :func:`_lower_bound` (the keel line's end points), :func:`_distances` (exact).
    """
    values = _far_bound(config, cart_x, uav_x)
    refined = np.zeros(values.size, dtype=bool)  # the keel line's end points looked at
    exact = np.zeros(values.size, dtype=bool)

    def refine(rows: np.ndarray, best: float) -> None:
        start, along, xs = _keel_line(config, cart_x[rows], uav_x[rows])
        bound = np.maximum(values[rows], _lower_bound(config, start, along, xs))
        pick = (bound <= best) | (bound <= 0.0)  # could be the smallest, or touching
        values[rows], refined[rows] = bound, True
        values[rows[pick]], exact[rows[pick]] = _distances(config, start[pick], along[pick], xs), True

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
        return (f"the UAV touches the cart at t = {self.contact_time_s:.9f} s: its underside comes within "
                f"{self.min_clearance_m * 1e3:.4g} mm of the deck (at t = {self.min_time_s:.6f} s)")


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
