"""The two-body state of the attached pair: the UAV on its compliant hook (``two_body_ode``).

The two-body model (``derivation/two_body.py``) carries the UAV's own state beside the cart's, in the
free-flight convention of ``uav_ode`` (:data:`catapult.contract.model.TWO_BODY_STATE`). Two ways to place the
UAV on the cart:

* :func:`rigid_two_body_state`: the hook undeflected, the UAV's state ``release_state(x)`` of the one-body
  model's state ``x`` (the hook carries nothing yet);
* :func:`quasi_static_state`: the hook deflected so that the UAV moves with the cradle at this instant, the
  deflection rate and its rate both zero (``edot = 0``, ``eddot = 0``): the deflection under the hook's
  quasi-static load ``e = K^-1 Q^SB``. Solved by Newton's method on the exported functions (the UAV's 12
  states are the unknowns, the cart's state is kept). This is the state the two-body launch starts from and
  the state in which the two models' accelerations are compared.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from catapult.contract.model import STATE, TWO_BODY_STATE
from catapult.model.equilibrium import EquilibriumNotFound, _newton
from catapult.runtime.functions import load, symbolic

__all__ = ["QuasiStatic", "quasi_static_state", "rigid_two_body_state"]

_N = STATE.size


def rigid_two_body_state(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The two-body state of the one-body state ``x`` with the hook undeflected.

    Parameters
    ----------
    x : numpy.ndarray, shape (12,)
        The pair's state (:data:`catapult.contract.model.STATE`).
    p : numpy.ndarray
        The parameter vector.

    Returns
    -------
    numpy.ndarray, shape (24,)
        ``[x, release_state(x, p)]`` (:data:`catapult.contract.model.TWO_BODY_STATE`).
    """
    x = np.asarray(x, dtype=float).ravel()
    uav = np.asarray(load("release_state")(x, p), dtype=float).ravel()
    return np.concatenate([x, uav])


@cache
def _residuals() -> ca.Function:
    """``(y, x_cart, u, p) -> (r, dr/dy)``: the hook's deflection rate and its rate, with the UAV's state ``y``."""
    ode, outputs = symbolic(load("two_body_ode")), symbolic(load("two_body_outputs"))
    y, x_cart = ca.SX.sym("y", _N), ca.SX.sym("x_cart", _N)
    u, p = ca.SX.sym("u", ode.size1_in(1)), ca.SX.sym("p", ode.size1_in(2))
    x2 = ca.vertcat(x_cart, y)
    e_dot = outputs(x2=x2, u=u, p=p)["hook_deflection_rate"]
    x2dot = ode(x2, u, p)
    r = ca.vertcat(e_dot, ca.jtimes(e_dot, x2, x2dot))
    return ca.Function("quasi_static_residuals", [y, x_cart, u, p], [r, ca.jacobian(r, y)])


@dataclass(frozen=True)
class QuasiStatic:
    """The two-body state with the hook at its quasi-static deflection.

    Attributes
    ----------
    state : numpy.ndarray, shape (24,)
        :data:`catapult.contract.model.TWO_BODY_STATE`.
    residual : float
        Largest ``|edot|`` [m/s, rad/s] or ``|eddot|`` [m/s^2, rad/s^2] left.
    iterations : int
        Newton iterations.
    """

    state: np.ndarray
    residual: float
    iterations: int


def quasi_static_state(x: np.ndarray, u: np.ndarray, p: np.ndarray, *, tol: float = 1e-8) -> QuasiStatic:
    """The UAV's state on the cart whose hook neither deflects nor accelerates its deflection at this instant.

    Parameters
    ----------
    x : numpy.ndarray, shape (12,)
        The cart's state (the pair's state of the one-body model).
    u : numpy.ndarray, shape (2,)
        ``[F_motor, T_uav]`` [N].
    p : numpy.ndarray
        The parameter vector.
    tol : float
        Tolerance on the residuals [m/s, m/s^2, rad/s, rad/s^2].

    Raises
    ------
    catapult.model.equilibrium.EquilibriumNotFound
        When Newton's method does not bring the residuals within ``tol`` (its residual is in the message).
    """
    x = np.asarray(x, dtype=float).ravel()
    u, p = np.asarray(u, dtype=float).ravel(), np.asarray(p, dtype=float).ravel()
    f = _residuals()

    def fun(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, jac = f(y, x, u, p)
        return np.asarray(r, dtype=float).ravel(), np.asarray(jac, dtype=float)

    start = rigid_two_body_state(x, p)[_N:]
    found = _newton(fun, start, tol)
    if not found.converged:
        raise EquilibriumNotFound(f"quasi-static hook deflection not found: residual {found.residual:.3g} after "
                                  f"{found.iterations} Newton iterations (tolerance {tol:g})")
    state = np.concatenate([x, found.y])
    assert state.size == TWO_BODY_STATE.size
    return QuasiStatic(state, found.residual, found.iterations)
