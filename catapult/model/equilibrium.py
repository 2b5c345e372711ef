"""Static levitation equilibrium and the rest state before a launch (paper sections 7 and 8).

Solved on the exported ODE itself, so it holds for whatever model ``generated/`` contains. Two problems:

* :func:`static_equilibrium`: the inputs ``u`` are given. Unknowns: the lateral position ``y_f``, height
  ``z_f``, roll, pitch and yaw; residuals: the lateral, vertical, roll, pitch and yaw accelerations at zero
  velocity. The along-track acceleration is not a residual (it is reported): on an inclined base the motor
  must hold the cart.
* :func:`held_equilibrium`: the motor thrust ``u[0]`` is an unknown too, and the along-track acceleration
  a residual: the cart at rest, held by the motor. :func:`initial_state` is this equilibrium of the pair
  (``cart_ode``, the UAV's propeller off): the start state of every launch and optimal profile.

Both put the pole at the start of the track, ``x_m = 0``: on a base inclined by ``theta_m/f`` (about y_f,
then banked about x_m; ``R_m/f`` of (5.5)) ``x_m = cos(theta_m/f) x_f - sin(theta_m/f) z_f``, so
``x_f = tan(theta_m/f) z_f`` is substituted inside the residuals and the gaps are those of the solved
state (nothing is moved after solving).

Method: Newton's method on the residual accelerations with the exact Jacobian (CasADi) and a backtracking
line search on the residual norm; converged when every residual is within ``tol`` (default 1e-12 m/s^2
or rad/s^2) — there is no step-size stopping rule, which stopped short at ~1e-9 on stiff levitation.
When Newton from the level-base guess fails, the equilibrium is continued from the level base
(``theta_m/f = phi_m/f = 0``) to the requested angles in adaptive steps. A solution counts only with every
container above the rail top (gap > 0, the levitation law's validity range); the numbers of a real
inability to levitate (weight normal to the rails against the zero-gap capacity, the smallest gap, the
angle reached) are in the message of :class:`LevitationImpossible`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, lru_cache

import casadi as ca
import numpy as np

from catapult.contract.model import REST_RESIDUALS, REST_UNKNOWNS, STATE
from catapult.contract.schema import P
from catapult.model import levitation_fit
from catapult.model.parameters import CatapultConfig, default_config, model_vector
from catapult.runtime.functions import load, symbolic

__all__ = [
    "Equilibrium",
    "EquilibriumNotFound",
    "LevitationImpossible",
    "held_equilibrium",
    "initial_state",
    "rest_equilibrium",
    "static_equilibrium",
]

#: The states solved for and the states whose rates vanish at rest (:data:`catapult.contract.model.REST_UNKNOWNS`,
#: :data:`catapult.contract.model.REST_RESIDUALS`), as positions in the state; held by the motor, ``Udot`` vanishes
#: too and the motor's thrust is the sixth unknown.
_FREE = tuple(STATE.index(n) for n in REST_UNKNOWNS)
_FREE_RESIDUAL = tuple(STATE.index(n) for n in REST_RESIDUALS)
_HELD_RESIDUAL = (STATE.index("U"), *_FREE_RESIDUAL)
_X_F, _Z = STATE.index("x_f"), STATE.index("z_f")

_INCLINATION = P.index("track.base_inclination_rad")
_BANK = P.index("track.base_bank_rad")

#: Newton iterations per solve; the line search halves the step at most this many times.
_MAX_ITER = 100
_MAX_HALVINGS = 40
#: Continuation from the level base: first step and smallest step (fractions of the requested angles).
_FIRST_STEP = 0.25
_MIN_STEP = 1.0 / 1024.0


class EquilibriumNotFound(RuntimeError):
    """Newton's method did not find the equilibrium (the message gives the residual and the state)."""


class LevitationImpossible(EquilibriumNotFound, ValueError):
    """No levitated equilibrium exists: a container would have to sit on (or in) its rail.

    A ``ValueError`` too: the configuration is refused before any work (CLI exit 2).

    Attributes
    ----------
    field : str
        The configuration field to change (``group.key``), for error reports.
    """

    def __init__(self, message: str, *, field: str = "levitation.field_factor") -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class Equilibrium:
    """Result of :func:`static_equilibrium` and :func:`held_equilibrium`.

    Attributes
    ----------
    state : numpy.ndarray
        The 12-state at rest in equilibrium (pole at ``x_m = 0``).
    residual : float
        Largest remaining acceleration of the residuals [m/s^2 or rad/s^2].
    along_track_accel : float
        ``Udot`` at rest [m/s^2]: zero on a level base or when held, otherwise what the motor must hold.
    u : numpy.ndarray
        The inputs of the equilibrium (for :func:`held_equilibrium`, ``u[0]`` is the holding thrust [N]).
    iterations : int
        Newton iterations used (summed over continuation steps).
    gaps : numpy.ndarray or None
        The four gaps [m] when an outputs function was given.
    """

    state: np.ndarray
    residual: float
    along_track_accel: float
    u: np.ndarray
    iterations: int
    gaps: np.ndarray | None = None


@cache
def _residual_functions(ode: ca.Function, held: bool) -> ca.Function:
    """``(y, u, p) -> (r, dr/dy)`` of the equilibrium, built once per ODE and problem."""
    ode = symbolic(ode)  # a compiled Function evaluates numbers only
    n_y = len(_FREE) + int(held)
    y = ca.SX.sym("y", n_y)
    u = ca.SX.sym("u", ode.size1_in(1))
    p = ca.SX.sym("p", ode.size1_in(2))
    x = ca.SX.zeros(STATE.size)
    for k, i in enumerate(_FREE):
        x[i] = y[k]
    x[_X_F] = ca.tan(p[_INCLINATION]) * x[_Z]  # x_m = 0
    n_u = ode.size1_in(1)
    u_used = (ca.vertcat(y[n_y - 1], *[u[i] for i in range(1, n_u)]) if held else u)
    xdot = ode(x, u_used, p)
    rows = _HELD_RESIDUAL if held else _FREE_RESIDUAL
    r = ca.vertcat(*[xdot[i] for i in rows])
    return ca.Function("equilibrium_residual", [y, u, p], [r, ca.jacobian(r, y)])


def _state(y: np.ndarray, p: np.ndarray) -> np.ndarray:
    x = np.zeros(STATE.size)
    x[list(_FREE)] = y[: len(_FREE)]
    x[_X_F] = math.tan(p[_INCLINATION]) * x[_Z]
    return x


@dataclass(frozen=True)
class _Newton:
    y: np.ndarray
    residual: float
    iterations: int
    converged: bool


def _newton(fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], y0: np.ndarray, tol: float) -> _Newton:
    """Damped Newton: full steps while they lower ``|r|_2``, halved otherwise; stops at ``|r|_inf <= tol``."""
    y = np.array(y0, dtype=float)
    r, jac = fun(y)
    norm = float(np.linalg.norm(r))
    for iteration in range(_MAX_ITER + 1):
        worst = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf
        if worst <= tol:
            return _Newton(y, worst, iteration, True)
        if iteration == _MAX_ITER or not np.all(np.isfinite(jac)):
            break
        step = np.linalg.lstsq(jac, -r, rcond=None)[0]
        t = 1.0
        for _ in range(_MAX_HALVINGS):
            trial = y + t * step
            r_trial, jac_trial = fun(trial)
            norm_trial = float(np.linalg.norm(r_trial))
            if np.isfinite(norm_trial) and norm_trial < norm:
                y, r, jac, norm = trial, r_trial, jac_trial, norm_trial
                break
            t *= 0.5
        else:
            break  # no step lowers the residual: a local minimum of |r| or the rounding floor
    worst = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf
    return _Newton(y, worst, _MAX_ITER, False)


def _level(p: np.ndarray, share: float) -> np.ndarray:
    q = np.array(p, dtype=float)
    q[_INCLINATION] *= share
    q[_BANK] *= share
    return q


def _solve(ode: ca.Function, p: np.ndarray, u: np.ndarray, y0: np.ndarray, held: bool, tol: float
           ) -> tuple[_Newton, float | None, int]:
    """Newton at ``p``; failing that, continuation of the base angles from the level base.

    Returns the last Newton result, the share of the requested angles reached (1 on success, ``None``
    when not even the level base has an equilibrium) and the iterations used.
    """
    fn = _residual_functions(ode, held)

    def at(q: np.ndarray) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
        def fun(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            r, jac = fn(y, u, q)
            return np.array(r).ravel(), np.array(jac)
        return fun

    direct = _newton(at(p), y0, tol)
    level = p[_INCLINATION] == 0.0 and p[_BANK] == 0.0
    if direct.converged or level:
        return direct, 1.0 if direct.converged else None, direct.iterations
    base = _newton(at(_level(p, 0.0)), y0, tol)
    iterations = direct.iterations + base.iterations
    if not base.converged:
        return base, None, iterations
    share, step, last = 0.0, _FIRST_STEP, base
    while share < 1.0:
        target = min(1.0, share + step)
        trial = _newton(at(_level(p, target)), last.y, tol)
        iterations += trial.iterations
        if trial.converged:
            share, last = target, trial
            step = min(2.0 * step, 1.0)
        else:
            step *= 0.5
            if step < _MIN_STEP:
                return trial, share, iterations
    return last, 1.0, iterations


def _zero_gap_capacity(p: np.ndarray) -> tuple[float, float]:
    """Largest vertical and lateral forces of the four containers together [N], both at zero gap.

    Vertical: on the centre line. Lateral: at the offset ``2 lam / sqrt(c_lat)`` where the guidance force
    of the law (:mod:`catapult.model.levitation_fit`) peaks.
    """
    def v(name: str) -> float:
        return float(p[P.index(f"levitation.{name}")])

    scale = levitation_fit.container_force_scale(v("discs_per_container"), v("disc_diameter_m"),
                                                 v("disc_thickness_m"), v("reference_disc_diameter_m"),
                                                 v("reference_disc_thickness_m"), v("field_factor"))
    a_c, lam, h_fc, c_lat = (scale * v("reference_force_N"), v("decay_length_m"), v("field_cooling_height_m"),
                             v("lateral_coefficient"))
    vertical = 4.0 * float(levitation_fit.vertical_force(0.0, a_c, lam, h_fc))
    if c_lat == 0.0:
        return vertical, 0.0
    peak = 2.0 * lam / math.sqrt(c_lat)
    return vertical, 4.0 * abs(float(levitation_fit.lateral_force(0.0, peak, a_c, lam, h_fc, c_lat)))


def _describe(p: np.ndarray, state: np.ndarray, gaps: np.ndarray | None, mass_kg: float | None) -> str:
    theta, phi = p[_INCLINATION], p[_BANK]
    vertical, lateral = _zero_gap_capacity(p)
    text = (f"track.base_inclination_rad = {theta:.6g} ({math.degrees(theta):.4g} deg), track.base_bank_rad = "
            f"{phi:.6g} ({math.degrees(phi):.4g} deg); the four containers carry at most {vertical:.6g} N "
            f"normal and {lateral:.6g} N lateral to the rails (zero gap)")
    if mass_kg is not None:
        g = float(p[P.index("environment.gravity_mps2")])
        weight = mass_kg * g * math.cos(theta)
        text += (f", against a weight of {weight * math.cos(phi):.6g} N normal and {weight * abs(math.sin(phi)):.6g} N "
                 "lateral")
    if gaps is not None:
        text += f"; smallest gap {1e3 * float(np.min(gaps)):.4g} mm (container {int(np.argmin(gaps))})"
    named = STATE.unpack(state)
    return text + f"; z_f = {named['z_f']:.6g} m, roll {named['phi']:.3g} rad, pitch {named['theta']:.3g} rad"


def _equilibrium(ode: ca.Function, p: np.ndarray, u: np.ndarray, held: bool, z_guess: float, tol: float,
                 outputs: ca.Function | None, mass_kg: float | None) -> Equilibrium:
    p = np.asarray(p, dtype=float).ravel()
    y0 = np.zeros(len(_FREE) + int(held))
    y0[_FREE.index(_Z)] = z_guess
    if held:
        y0[-1] = u[0]
    newton, share, iterations = _solve(ode, p, u, y0, held, tol)
    state = _state(newton.y, p)
    u_eq = np.array(u, dtype=float)
    if held:
        u_eq[0] = _holding_thrust(ode, state, u_eq, p, float(newton.y[-1]), tol)
    gaps = None
    if outputs is not None:
        gaps = np.array(outputs.call({"x": state, "u": u_eq, "p": p})["gaps"]).ravel()
    if not newton.converged:
        detail = _describe(p, state, gaps, mass_kg)
        if share is not None:
            reached = _level(p, share)
            field = "track.base_inclination_rad"
            if mass_kg is not None and p[_BANK] != 0.0:
                g = float(p[P.index("environment.gravity_mps2")])
                lateral = mass_kg * g * math.cos(p[_INCLINATION]) * abs(math.sin(p[_BANK]))
                field = "track.base_bank_rad" if lateral >= _zero_gap_capacity(p)[1] else field
            raise LevitationImpossible(
                f"the cart cannot levitate: its equilibrium exists only up to {100 * share:.4g} % of the base "
                f"angles (inclination {math.degrees(reached[_INCLINATION]):.4g} deg, bank "
                f"{math.degrees(reached[_BANK]):.4g} deg; residual acceleration {newton.residual:.3g} beyond): "
                f"{detail}", field=field)
        if gaps is not None and np.min(gaps) <= 0.0:
            raise LevitationImpossible(f"the cart cannot levitate: Newton ends with a container in its rail: "
                                       f"{detail}")
        raise EquilibriumNotFound(f"static equilibrium not found: residual acceleration {newton.residual:.3g} "
                                  f"after {iterations} Newton iterations ({detail})")
    if gaps is not None and np.min(gaps) <= 0.0:
        detail = _describe(p, state, gaps, mass_kg)
        raise LevitationImpossible(f"the cart cannot levitate: at equilibrium a container would sit in its rail: "
                                   f"{detail}")
    udot = float(np.array(ode(state, u_eq, p)).ravel()[STATE.index("U")])
    return Equilibrium(state, newton.residual, udot, u_eq, iterations, gaps)


def _holding_thrust(ode: ca.Function, state: np.ndarray, u: np.ndarray, p: np.ndarray, thrust_N: float,
                    tol: float) -> float:
    """Newton's holding thrust [N], or exactly 0 when it is below the solve's resolution.

    The along-track acceleration is affine in the motor thrust, ``Udot = Udot(0) + F / m``; a thrust whose
    acceleration ``|F| / m`` is within ``tol`` of zero is the model's rounding (about 1e-21 N on a level base,
    where the holding thrust is 0 by the symmetry of the loads along the track), not a load, and is returned
    as 0.0.
    """
    rate = np.array([1.0 if k == 0 else 0.0 for k in range(len(u))])
    column = STATE.index("U")
    per_newton = abs(float(np.array(ode(state, u + rate, p)).ravel()[column])
                     - float(np.array(ode(state, u, p)).ravel()[column]))
    return 0.0 if abs(thrust_N) * per_newton <= tol else thrust_N


def static_equilibrium(ode: ca.Function, p: np.ndarray, u: np.ndarray | None = None, *,
                       z_guess: float = -0.04, tol: float = 1e-12, outputs: ca.Function | None = None
                       ) -> Equilibrium:
    """The rest state of ``ode(x, u, p)`` at ``x_m = 0`` where the lateral, heave, roll, pitch and yaw
    accelerations vanish, for given inputs ``u``.

    Parameters
    ----------
    ode : casadi.Function
        ``cart_ode`` or ``cart_alone_ode``.
    p : numpy.ndarray
        Parameter vector.
    u : numpy.ndarray, optional
        Inputs (zeros by default).
    z_guess : float
        Starting height of the pole [m] (negative: above the rails, z is down).
    tol : float
        Tolerance on every residual acceleration [m/s^2, rad/s^2].
    outputs : casadi.Function, optional
        The outputs function of ``ode`` (``cart_outputs`` or ``cart_alone_outputs``): the gaps are then
        checked to be positive and returned.

    Raises
    ------
    LevitationImpossible
        When the equilibrium puts a container on or in its rail, or exists only up to part of the base
        angles (the message gives the numbers).
    EquilibriumNotFound
        When Newton's method fails otherwise (the message gives the residual and the state).
    """
    u = np.zeros(ode.size1_in(1)) if u is None else np.asarray(u, dtype=float)
    return _equilibrium(ode, p, u, False, z_guess, tol, outputs, None)


def held_equilibrium(ode: ca.Function, p: np.ndarray, u_rest: np.ndarray | None = None, *,
                     z_guess: float = -0.04, tol: float = 1e-12, outputs: ca.Function | None = None,
                     mass_kg: float | None = None) -> Equilibrium:
    """The rest state of ``ode`` at ``x_m = 0`` held by the motor: all six accelerations vanish.

    The unknowns are those of :func:`static_equilibrium` and the motor thrust ``u[0]`` [N].

    Parameters
    ----------
    ode : casadi.Function
        ``cart_ode`` or ``cart_alone_ode`` (motor thrust first in ``u``).
    p : numpy.ndarray
        Parameter vector.
    u_rest : numpy.ndarray, optional
        The inputs after the motor thrust (zeros by default; for ``cart_ode`` the UAV's thrust [N]).
    z_guess, tol, outputs
        As for :func:`static_equilibrium`.
    mass_kg : float, optional
        The mass carried [kg], only to quote the weight in an error message.

    Returns
    -------
    Equilibrium
        ``u[0]`` is the holding thrust (exactly 0.0 when its along-track acceleration is within ``tol``: on a
        level base); ``along_track_accel`` is within ``tol`` of zero.

    Raises
    ------
    LevitationImpossible, EquilibriumNotFound
        As for :func:`static_equilibrium`.
    """
    n_rest = ode.size1_in(1) - 1
    rest = np.zeros(n_rest) if u_rest is None else np.asarray(u_rest, dtype=float).ravel()
    return _equilibrium(ode, p, np.concatenate([[0.0], rest]), True, z_guess, tol, outputs, mass_kg)


def initial_state(config: CatapultConfig | None = None) -> np.ndarray:
    """The pair at rest before the launch: levitating in static equilibrium at ``x_m = 0``, held by the motor.

    :func:`held_equilibrium` of ``cart_ode`` with the UAV's propeller off. Computed once per parameter
    vector.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).

    Returns
    -------
    numpy.ndarray
        The 12-state (a fresh copy).

    Raises
    ------
    LevitationImpossible
        When no levitated rest state exists (the message gives the numbers).
    """
    return rest_equilibrium(config).state.copy()


def rest_equilibrium(config: CatapultConfig | None = None) -> Equilibrium:
    """The :class:`Equilibrium` of :func:`initial_state` (state, holding thrust ``u[0]`` [N], gaps).

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).

    Raises
    ------
    LevitationImpossible
        When no levitated rest state exists (the message gives the numbers).
    """
    config = default_config() if config is None else config
    return _rest(tuple(model_vector(config)), config.cart.mass_kg + config.uav.mass_kg)


@lru_cache(maxsize=64)
def _rest(p_values: tuple[float, ...], mass_kg: float) -> Equilibrium:
    eq = held_equilibrium(load("cart_ode"), np.array(p_values), np.zeros(1), outputs=load("cart_outputs"),
                          mass_kg=mass_kg)
    for array in (eq.state, eq.u, eq.gaps):
        array.setflags(write=False)  # shared by every caller of the cache
    return eq
