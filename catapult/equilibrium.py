"""Static levitation equilibrium: the state at rest where the levitation forces carry the weight.

Solved with CasADi's Newton root finder on the exported ODE itself, so it holds for whatever model
``generated/`` contains: the unknowns are height ``z_f``, roll and pitch; the residuals are the vertical,
roll and pitch accelerations at zero velocity.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["Equilibrium", "static_equilibrium"]

_UNKNOWN = (2, 3, 4)  # z_f, phi, theta
_RESIDUAL = (8, 9, 10)  # Wdot, Pdot, Qdot


@dataclass(frozen=True)
class Equilibrium:
    """Result of :func:`static_equilibrium`.

    Attributes
    ----------
    state : numpy.ndarray
        The 12-state at rest in equilibrium.
    residual : float
        Largest remaining acceleration [m/s^2 or rad/s^2].
    """

    state: np.ndarray
    residual: float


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
    y = ca.SX.sym("y", 3)
    x = ca.SX.zeros(12)
    for k, i in enumerate(_UNKNOWN):
        x[i] = y[k]
    xdot = ode(x, u, p)
    res = ca.vertcat(*[xdot[i] for i in _RESIDUAL])
    g = ca.Function("g", [y], [res])
    solver = ca.rootfinder("equilibrium", "newton", g, {"abstol": tol, "max_iter": 100, "error_on_fail": False})
    sol = np.array(solver(ca.DM([z_guess, 0.0, 0.0]))).ravel()
    state = np.zeros(12)
    state[list(_UNKNOWN)] = sol
    residual = float(np.max(np.abs(np.array(g(sol)).ravel())))
    if not np.isfinite(residual) or residual > 1e3 * tol:
        raise RuntimeError(f"static equilibrium not found: residual acceleration {residual:.3g} at z_f = "
                           f"{sol[0]:.6g} m (the levitation may not carry the weight)")
    return Equilibrium(state, residual)
