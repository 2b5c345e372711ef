"""Event functions and their location by bracketing root finding.

An event is the zero crossing of a scalar function ``g(t, x)`` in a given direction (rising: ``g`` goes
from below zero to zero or above; falling: from above to zero or below). The engine
(:mod:`catapult.simulate.engine`) evaluates every event function at the end of each output step; on a
sign change it locates the crossing inside the step by re-integrating from the step's start over a
fraction ``tau`` of it, with :func:`locate_crossing` (Illinois' modified regula falsi, started from a cubic
Hermite estimate, safeguarded so that the bracket always shrinks) until the bracket is no wider than the
tolerance (1e-9 s by default). The reported time is the end of the final bracket on the far side of the
crossing, so the located state satisfies the event condition.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum, StrEnum

import numpy as np

from catapult.contract.model import CONTAINERS

__all__ = ["CONTAINER_NAMES", "Crossing", "Direction", "EventKind", "EventSpec", "crossed", "hermite_root",
           "locate_crossing", "predicted_crossing"]

#: The four containers, in the order of ``gaps`` of ``cart_outputs`` (:data:`catapult.contract.model.CONTAINERS`).
CONTAINER_NAMES: tuple[str, ...] = tuple(c.name for c in CONTAINERS)


class EventKind(StrEnum):
    """What happened.

    Attributes
    ----------
    RELEASE
        The cart releases the UAV (criterion ``launch.release``).
    POWERED_END
        The cart reaches the end of the powered section, ``x_m = track.powered_length_m``.
    RAIL_CONTACT
        A container's levitation gap reaches zero; stops the cart's run.
    CART_STOPPED
        The cart's speed along the rails falls to zero.
    OVERRUN
        The cart reaches the end of the track, ``x_m = powered + braking length``.
    UAV_GROUND
        The UAV's centre of mass comes down to ``z_f = 0``, the height of the rail top at the start.
    UAV_PITCH_LIMIT
        The UAV's pitch reaches the guard of the (5.6) singularity (:data:`catapult.contract.model.PITCH_LIMIT_RAD`,
        89.9 deg); its flight is not integrated further.
    TRACK_START
        The cart moves backwards past the start of the rails, taken a container spacing
        (``cart.container_x_m``) behind its rest position; stops the cart's run.
    TIME_LIMIT
        A phase reached its time limit (:class:`~catapult.simulate.options.SimulationOptions`).
    """

    RELEASE = "release"
    POWERED_END = "powered_end"
    RAIL_CONTACT = "rail_contact"
    CART_STOPPED = "cart_stopped"
    OVERRUN = "overrun"
    UAV_GROUND = "uav_ground"
    UAV_PITCH_LIMIT = "uav_pitch_limit"
    TRACK_START = "track_start"
    TIME_LIMIT = "time_limit"

    @property
    def foreseen(self) -> bool:
        """Whether the engine sizes its integrator calls on this event's predicted crossing
        (:func:`predicted_crossing`): the events that end a segment in the normal course of a launch (release,
        end of the powered section, cart stopped, overrun), whose functions are smooth and monotone there.
        The guards (rail contact, the UAV's ground and pitch limits, the start of the track) are not: a gap
        oscillates with the levitation and the UAV's height and pitch dip after the release, so their
        extrapolations would cut every call short (a rail contact predicted 0.07 s after the start of a
        default launch); they are found from the samples like every event."""
        return self in (EventKind.RELEASE, EventKind.POWERED_END, EventKind.CART_STOPPED, EventKind.OVERRUN)


class Direction(IntEnum):
    """Direction of a zero crossing that counts."""

    FALLING = -1
    RISING = 1


@dataclass(frozen=True)
class EventSpec:
    """One event function of a segment.

    Attributes
    ----------
    kind : EventKind
        What the crossing means.
    direction : Direction
        Which crossings count.
    index : int or None
        The container, for :attr:`EventKind.RAIL_CONTACT` (0-3, order of :data:`CONTAINER_NAMES`).
    """

    kind: EventKind
    direction: Direction
    index: int | None = None

    @property
    def label(self) -> str:
        """``"rail_contact[rear-left]"``, ``"release"``, ..."""
        return self.kind.value if self.index is None else f"{self.kind.value}[{CONTAINER_NAMES[self.index]}]"


def crossed(before: np.ndarray, after: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Which event functions crossed zero between two evaluations (elementwise, boolean).

    Rising: ``before < 0 <= after``; falling: ``before > 0 >= after``. A function that starts exactly at
    zero has not crossed (it must leave zero first); NaN never crosses.

    Parameters
    ----------
    before, after : numpy.ndarray
        The event functions at the start and the end of a step.
    directions : numpy.ndarray
        The direction of each (``Direction`` values: 1 rising, -1 falling).
    """
    # every event as a rising one: a falling g is a rising -g (NaN compares false either way)
    return (before * directions < 0.0) & (after * directions >= 0.0)


def predicted_crossing(values: np.ndarray, rates: np.ndarray, accels: np.ndarray, directions: np.ndarray
                       ) -> float:
    """Time [s] to the earliest crossing of the event functions' second-order Taylor expansions (``inf``: none).

    Each function is extrapolated as ``g + g' s + g'' s^2 / 2`` from its value and its first two time
    derivatives along the trajectory; a function counts only when it is on the near side of its crossing
    (below zero for a rising one, above for a falling one). The prediction sizes the next integrator call
    (:mod:`catapult.simulate.engine`); it never decides an event, which is still found from the samples. For a
    function that is exactly quadratic in time (a position under constant acceleration, a speed under a
    constant braking force) it is the exact crossing time.

    Parameters
    ----------
    values, rates, accels : numpy.ndarray
        ``g``, ``dg/dt`` [1/s] and ``d2g/dt2`` [1/s^2] of every event function at the same instant.
    directions : numpy.ndarray
        The direction of each (:class:`Direction` values).
    """
    # h = direction * g goes from below zero to zero: the smallest s > 0 with h0 + h1 s + h2 s^2 / 2 = 0.
    h0, h1, h2 = (directions * np.asarray(v, dtype=float) for v in (values, rates, accels))
    earliest = math.inf
    for c0, c1, c2 in zip(h0.tolist(), h1.tolist(), h2.tolist(), strict=True):  # Python floats: overflow is inf
        if not (c0 < 0.0 and math.isfinite(c1) and math.isfinite(c2)):
            continue
        if c2 == 0.0:
            root = -c0 / c1 if c1 > 0.0 else math.inf
        else:
            disc = c1 * c1 - 2.0 * c2 * c0
            if disc < 0.0:
                continue
            # the smaller positive root of c2/2 s^2 + c1 s + c0 (c0 < 0), in the cancellation-free form
            q = -(c1 + math.copysign(math.sqrt(disc), c1 if c1 != 0.0 else 1.0))
            roots = [r for r in ((q / c2) if q != 0.0 else math.inf, (2.0 * c0 / q) if q != 0.0 else math.inf)
                     if r > 0.0]
            root = min(roots, default=math.inf)
        earliest = min(earliest, root)
    return earliest


def hermite_root(h: float, g0: float, g1: float, d0: float, d1: float) -> float | None:
    """Smallest root in ``(0, h)`` of the cubic Hermite interpolant of ``g`` (values ``g0, g1``, slopes ``d0, d1``).

    Returns ``None`` when the slopes are not finite or the cubic has no root inside (the caller falls back
    to the secant).

    Parameters
    ----------
    h : float
        Length of the step [s].
    g0, g1 : float
        ``g`` at the start and the end.
    d0, d1 : float
        Its slopes there [1/s].

    Notes
    -----
    In the step's unit time ``s``, ``p(s) = g0 h00 + h d0 h10 + g1 h01 + h d1 h11``. The roots of ``p'`` (in
    closed form) cut ``[0, 1]`` into pieces on which ``p`` is monotone; the first piece whose ends differ in
    sign holds the smallest root, found by Newton's method kept inside the piece's bracket (bisection when a
    step leaves it), in Python floats: 4 us, against 26-30 us for the companion-matrix eigenvalue problem of
    ``numpy.roots`` for the one root wanted.
    """
    h, g0, g1, d0, d1 = float(h), float(g0), float(g1), float(d0), float(d1)  # NumPy scalars are 3x slower
    if not all(math.isfinite(v) for v in (g0, g1, d0, d1)):
        return None
    c3 = 2 * g0 + h * d0 - 2 * g1 + h * d1
    c2 = -3 * g0 - 2 * h * d0 + 3 * g1 - h * d1
    c1 = h * d0

    def p(s: float) -> float:
        return ((c3 * s + c2) * s + c1) * s + g0

    def dp(s: float) -> float:
        return (3 * c3 * s + 2 * c2) * s + c1

    cuts = [0.0, *sorted(r for r in _quadratic_roots(3 * c3, 2 * c2, c1) if 0.0 < r < 1.0), 1.0]
    for a, b in itertools.pairwise(cuts):
        pa, pb = p(a), p(b)
        if a > 0.0 and pa == 0.0:
            return a * h
        if pa == 0.0:  # g0 = 0: the root at s = 0 is not inside; p's sign just after it is its first non-zero
            pa = next((c for c in (c1, c2, c3) if c != 0.0), 0.0)  # coefficient's (0: p is zero, no crossing)
            if pa == 0.0:
                return None
        if pb == 0.0 and b < 1.0:
            return b * h
        if (pa < 0.0) == (pb < 0.0) or pb == 0.0:
            continue
        rising = pb > pa
        s = a - pa / (pb - pa) * (b - a)  # regula falsi start
        for _ in range(100):
            value = p(s)
            if value == 0.0:
                break
            if (value > 0.0) == rising:
                b = s
            else:
                a = s
            slope = dp(s)
            step = s - value / slope if slope != 0.0 else math.nan
            s_next = step if a < step < b else 0.5 * (a + b)
            if abs(s_next - s) <= 4.0 * math.ulp(max(s, s_next)) or b - a <= 4.0 * math.ulp(b):
                s = s_next
                break
            s = s_next
        return s * h
    return None


def _quadratic_roots(a: float, b: float, c: float) -> tuple[float, ...]:
    """Real roots of ``a s^2 + b s + c`` (cancellation-free form; a linear or constant one when ``a == 0``)."""
    if a == 0.0:
        return (-c / b,) if b != 0.0 else ()
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return ()
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b if b != 0.0 else 1.0))
    return (q / a, c / q) if q != 0.0 else (0.0,)


@dataclass(frozen=True)
class Crossing:
    """A located crossing: the final bracket ``[before, after]`` of its time and the state at ``after``.

    Attributes
    ----------
    before, after : float
        The final bracket of the crossing time, from the step's start [s].
    state : numpy.ndarray
        The state at ``after``.
    value : float
        The event function at ``after``.
    evaluations : int
        Evaluations of the event function spent.
    """

    before: float
    after: float
    state: np.ndarray
    value: float
    evaluations: int


def locate_crossing(fun: Callable[[float], tuple[float, np.ndarray]], h: float, g0: float, g1: float,
                    x1: np.ndarray, *, xtol: float, guess: float | None = None, max_evaluations: int = 100
                    ) -> Crossing:
    """Locate the crossing of ``g`` in ``(0, h]`` to a bracket no wider than ``xtol``.

    Parameters
    ----------
    fun : callable
        ``tau -> (g(tau), x(tau))``: the event function and the state after re-integrating ``tau`` from the
        step's start.
    h : float
        Length of the step [s]; ``g0 = g(0)`` and ``g1 = g(h)`` have opposite signs (``g1`` may be zero).
    x1 : numpy.ndarray
        The state at ``h``.
    xtol : float
        Largest width of the final bracket [s].
    guess : float, optional
        First trial point (the cubic Hermite estimate); the secant point otherwise.
    g0, g1 : float
        ``g(0)`` and ``g(h)``, of opposite signs (``g1`` may be zero).
    max_evaluations : int
        Largest number of evaluations of ``fun``.

    Returns
    -------
    Crossing
        Times relative to the step's start.

    Notes
    -----
    Illinois' method (Dowell and Jarratt 1971): regula falsi, halving the value kept at an end that stays
    twice in a row. Each trial point is kept at least ``xtol / 2`` inside the bracket, so every evaluation
    shrinks it by that much at least, and the iteration ends with a bracket of width <= ``xtol``.
    """
    if g1 == 0.0:
        return Crossing(h, h, x1, g1, 0)
    a, fa, b, fb, xb, gb = 0.0, g0, h, g1, x1, g1
    kept = 0
    evaluations = 0
    trial = guess
    while b - a > xtol:
        if evaluations >= max_evaluations:
            break
        if trial is None or not (a < trial < b):
            trial = b - fb * (b - a) / (fb - fa)
        margin = 0.5 * xtol
        trial = min(max(trial, a + margin), b - margin)
        fc, xc = fun(trial)
        evaluations += 1
        if not math.isfinite(fc):
            raise FloatingPointError(f"event function not finite at tau = {trial!r} s")
        if fc == 0.0:  # an exact root: the bracket closes on it
            return Crossing(trial, trial, xc, fc, evaluations)
        if (fc > 0) == (fa > 0):
            a, fa = trial, fc
            if kept == -1:
                fb *= 0.5
            kept = -1
        else:
            b, fb, xb, gb = trial, fc, xc, fc
            if kept == 1:
                fa *= 0.5
            kept = 1
        trial = None
    return Crossing(a, b, xb, gb, evaluations)
