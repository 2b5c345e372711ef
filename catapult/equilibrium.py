"""Static levitation equilibrium: the state at rest where the levitation forces carry the weight.

Solved with CasADi's Newton root finder on the exported ODE itself, so it holds for whatever model
``generated/`` contains: the unknowns are the lateral position ``y_f``, height ``z_f``, roll, pitch and yaw;
the residuals are the lateral, vertical, roll, pitch and yaw accelerations at zero velocity. The along-track
acceleration is not a residual: on an inclined base the motor must hold the cart (it is reported).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from contract.model import REST_RESIDUALS, REST_UNKNOWNS, STATE

from .functions import symbolic

__all__ = ["Equilibrium", "static_equilibrium"]

#: The states solved for and the states whose rates vanish at rest (:data:`contract.model.REST_UNKNOWNS`,
#: :data:`contract.model.REST_RESIDUALS`), as positions in the state.
_UNKNOWN = tuple(STATE.index(n) for n in REST_UNKNOWNS)
_RESIDUAL = tuple(STATE.index(n) for n in REST_RESIDUALS)
_Z, _U = STATE.index("z_f"), STATE.index("U")


@dataclass(frozen=True)
class Equilibrium:
    """Result of :func:`static_equilibrium`.

    Attributes
    ----------
    state : numpy.ndarray
        The 12-state at rest in equilibrium.
    residual : float
        Largest remaining acceleration of the residuals [m/s^2 or rad/s^2].
    along_track_accel : float
        ``Udot`` at rest [m/s^2]: zero on a level base, what the motor must hold on an inclined one.
    """

    state: np.ndarray
    residual: float
    along_track_accel: float


def static_equilibrium(ode: ca.Function, p: np.ndarray, u: np.ndarray | None = None, *,
                       z_guess: float = -0.04, tol: float = 1e-12) -> Equilibrium:
    """Find the rest state of ``ode(x, u, p)`` where heave, roll and pitch accelerations vanish.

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
        Tolerance on the residual accelerations.

    Raises
    ------
    RuntimeError
        When Newton's method does not converge (the message gives the residual): the levitation cannot
        carry the weight anywhere near the guess.
    """
    n_u = ode.size1_in(1)
    u = np.zeros(n_u) if u is None else np.asarray(u, dtype=float)
    solver, residuals = _solver(ode, tol)
    guess = np.zeros(len(_UNKNOWN))
    guess[_UNKNOWN.index(_Z)] = z_guess
    sol = np.array(solver(guess, ca.vertcat(u, p))).ravel()
    state = np.zeros(STATE.size)
    state[list(_UNKNOWN)] = sol
    residual = float(np.max(np.abs(np.array(residuals(sol, ca.vertcat(u, p))).ravel())))
    if not np.isfinite(residual) or residual > 1e3 * tol:
        raise RuntimeError(f"static equilibrium not found: residual acceleration {residual:.3g} at z_f = "
                           f"{state[_Z]:.6g} m (the levitation may not carry the weight)")
    udot = float(np.array(ode(state, u, p)).ravel()[_U])
    return Equilibrium(state, residual, udot)


@cache
def _solver(ode: ca.Function, tol: float) -> tuple[ca.Function, ca.Function]:
    """Newton root finder on the residual accelerations, built once per ODE."""
    ode = symbolic(ode)
    y = ca.SX.sym("y", len(_UNKNOWN))
    up = ca.SX.sym("up", ode.size1_in(1) + ode.size1_in(2))
    n_u = ode.size1_in(1)
    x = ca.SX.zeros(STATE.size)
    for k, i in enumerate(_UNKNOWN):
        x[i] = y[k]
    xdot = ode(x, up[:n_u], up[n_u:])
    g = ca.Function("residuals", [y, up], [ca.vertcat(*[xdot[i] for i in _RESIDUAL])])
    options = {"abstol": tol, "max_iter": 100, "error_on_fail": False}
    return ca.rootfinder("equilibrium", "newton", g, options), g
