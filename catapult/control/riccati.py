"""The discrete-time Riccati recursion of a finite-horizon, time-varying LQR.

For ``e_{k+1} = A_k e_k + B_k w_k`` (``k = 0 .. N-1``) and the cost ``e_N' Q_N e_N + sum_k (e_k' Q e_k +
w_k' R w_k)`` the optimal feedback is ``w_k = -K_k e_k`` with, backwards from ``P_N = Q_N``,

``K_k = (R + B_k' P_{k+1} B_k)^-1 B_k' P_{k+1} A_k`` and ``P_k = Q + A_k' P_{k+1} (A_k - B_k K_k)``

(e.g. Anderson and Moore, "Optimal Control: Linear Quadratic Methods", section 2.4). On a time-invariant
``(A, B)`` ``P_k`` converges, far from the end, to the stabilising solution of the discrete algebraic Riccati
equation (the test compares it with :func:`scipy.linalg.solve_discrete_are`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RiccatiSolution", "riccati_backward", "zoh_scalar"]


@dataclass(frozen=True)
class RiccatiSolution:
    """Gains and cost-to-go of :func:`riccati_backward`.

    Attributes
    ----------
    K : numpy.ndarray
        Feedback gains, shape ``(N, m, n)``.
    P : numpy.ndarray
        Cost-to-go matrices, shape ``(N + 1, n, n)`` (``P[N] = Q_N``).
    """

    K: np.ndarray
    P: np.ndarray


def riccati_backward(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Q_N: np.ndarray) -> RiccatiSolution:
    """The backward Riccati recursion of the module docstring.

    Parameters
    ----------
    A : numpy.ndarray
        Transition matrices, shape ``(N, n, n)``.
    B : numpy.ndarray
        Input matrices, shape ``(N, n, m)``.
    Q, R, Q_N : numpy.ndarray
        Running state weight ``(n, n)``, input weight ``(m, m)`` (positive definite) and terminal weight ``(n, n)``.

    Raises
    ------
    ValueError
        On shapes that do not fit, naming the argument.
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    Q, R, Q_N = (np.atleast_2d(np.asarray(w, dtype=float)) for w in (Q, R, Q_N))
    if A.ndim != 3 or A.shape[1] != A.shape[2]:
        raise ValueError(f"A has shape {A.shape}: expected (N, n, n)")
    N, n = A.shape[0], A.shape[1]
    if B.ndim != 3 or B.shape[:2] != (N, n):
        raise ValueError(f"B has shape {B.shape}: expected ({N}, {n}, m)")
    m = B.shape[2]
    for name, w, size in (("Q", Q, n), ("R", R, m), ("Q_N", Q_N, n)):
        if w.shape != (size, size):
            raise ValueError(f"{name} has shape {w.shape}: expected ({size}, {size})")
    K = np.zeros((N, m, n))
    P = np.zeros((N + 1, n, n))
    P[N] = Q_N
    for k in range(N - 1, -1, -1):
        a, b, p = A[k], B[k], P[k + 1]
        K[k] = np.linalg.solve(R + b.T @ p @ b, b.T @ p @ a)
        P[k] = Q + a.T @ p @ (a - b @ K[k])
        P[k] = (P[k] + P[k].T) / 2
    return RiccatiSolution(K, P)


def zoh_scalar(alpha: np.ndarray, b: np.ndarray, dt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of ``de/dt = alpha e + b w`` over ``dt``: ``(phi, gamma)`` with
    ``phi = exp(alpha dt)`` and ``gamma = b dt (exp(alpha dt) - 1) / (alpha dt)`` (``b dt`` as ``alpha dt -> 0``).

    Parameters
    ----------
    alpha, b, dt : numpy.ndarray
        Rates [1/s], input gains and intervals [s], of one shape.
    """
    alpha, b, dt = (np.asarray(v, dtype=float) for v in (alpha, b, dt))
    z = alpha * dt
    ratio = np.ones_like(z)
    small = np.abs(z) < 1e-8
    ratio[~small] = np.expm1(z[~small]) / z[~small]
    return np.exp(z), b * dt * ratio
