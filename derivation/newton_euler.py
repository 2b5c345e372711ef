"""Newton–Euler equations of a 6-DOF rigid body about an arbitrary body-fixed pole (paper section 6).

Derivation, all in the body frame s with the pole O fixed in the body (not necessarily the centre of mass):

* momentum ``Pi = m V + Omega x S`` and angular momentum about O ``K = S x V + I Omega``, with the static
  moments ``S = m r_c`` and the inertia tensor ``I`` about O (:func:`momentum`, :func:`angular_momentum`);
* the inertial laws ``d Pi/dt = F`` and ``d K_O/dt + v_O x Pi = M_O`` written with the body-frame
  derivative (transport theorem ``d/dt = partial/partial t + Omega x``) give (6.1) and (6.2)
  (:func:`body_frame_laws`);
* ``[Pi; K]`` is linear in ``nu = [U, V, W, P, Q, R]``: its Jacobian is the inertia matrix ``M`` of (6.4),
  and, the mass properties being constant, ``partial [Pi; K]/partial t = M nu_dot`` (:func:`mass_matrix`);
* the gyroscopic terms ``[Omega x Pi; Omega x K + V x Pi]`` are linear in ``[Pi; K]``: their Jacobian with
  respect to ``[Pi; K]`` is the matrix ``K`` of (6.5) (:func:`kinematic_matrix`), so that (6.3) reads
  ``M nu_dot + K M nu = Q``;
* the explicit form ``nu_dot = M^-1 (Q - K M nu)`` uses the block structure of ``M``: eliminating
  ``Vdot`` leaves the inertia about the centre of mass, ``I_c = I + skew(S)^2 / m`` (parallel-axis
  theorem), whose 3x3 inverse is taken symbolically (:func:`mass_matrix_inverse`, :func:`nu_dot`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from derivation.symbols import MASS, NU, NU_DOT, WRENCH, inertia_tensor, static_moment

__all__ = [
    "NewtonEuler",
    "angular_momentum",
    "bias",
    "body_frame_laws",
    "derive",
    "equations_of_motion",
    "kinematic_matrix",
    "mass_matrix",
    "mass_matrix_inverse",
    "momentum",
    "nu_dot",
]

#: Stand-ins for the components of Pi and K when the gyroscopic terms are differentiated with respect to them.
_PI = sp.Matrix(sp.symbols("Pi_x Pi_y Pi_z", real=True))
_K = sp.Matrix(sp.symbols("K_x K_y K_z", real=True))


def _split(nu: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    return sp.Matrix(nu[0:3]), sp.Matrix(nu[3:6])


def momentum(mass: sp.Matrix = MASS, nu: sp.Matrix = NU) -> sp.Matrix:
    """Momentum ``Pi = m V + Omega x S`` [kg m/s] of a body whose pole moves at ``V`` (section 6).

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    nu : sympy.Matrix
        Body velocities ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    """
    v, w = _split(nu)
    return mass[0] * v + w.cross(static_moment(mass))


def angular_momentum(mass: sp.Matrix = MASS, nu: sp.Matrix = NU) -> sp.Matrix:
    """Angular momentum about the pole ``K = S x V + I Omega`` [kg m^2/s] (section 6).

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    nu : sympy.Matrix
        Body velocities ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    """
    v, w = _split(nu)
    return static_moment(mass).cross(v) + inertia_tensor(mass) * w


def mass_matrix(mass: sp.Matrix = MASS) -> sp.Matrix:
    """Inertia matrix ``M`` of (6.4): the Jacobian of ``[Pi; K]`` with respect to ``nu``.

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    """
    h = sp.Matrix.vstack(momentum(mass, NU), angular_momentum(mass, NU))
    return sp.expand(h.jacobian(NU))


def _gyroscopic(nu: sp.Matrix, pi: sp.Matrix, k: sp.Matrix) -> sp.Matrix:
    v, w = _split(nu)
    return sp.Matrix.vstack(w.cross(pi), w.cross(k) + v.cross(pi))


def kinematic_matrix(nu: sp.Matrix = NU) -> sp.Matrix:
    """Matrix ``K`` of (6.5): the Jacobian of ``[Omega x Pi; Omega x K + V x Pi]`` with respect to ``[Pi; K]``.

    Parameters
    ----------
    nu : sympy.Matrix
        Body velocities ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    """
    return _gyroscopic(nu, _PI, _K).jacobian(sp.Matrix.vstack(_PI, _K))


def bias(mass: sp.Matrix = MASS, nu: sp.Matrix = NU) -> sp.Matrix:
    """Gyroscopic terms ``K M nu = [Omega x Pi; Omega x K + V x Pi]`` of (6.3) [N; N m].

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    nu : sympy.Matrix
        Body velocities ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    """
    return sp.expand(kinematic_matrix(nu) * mass_matrix(mass) * nu)


def body_frame_laws(mass: sp.Matrix = MASS, nu: sp.Matrix = NU, nu_dot: sp.Matrix = NU_DOT) -> sp.Matrix:
    """(6.1) and (6.2) as residuals ``[dPi/dt + Omega x Pi - F; dK/dt + Omega x K + V x Pi - M]``.

    The local derivatives are those of :func:`momentum` and :func:`angular_momentum` with the mass
    properties constant, i.e. ``Pi`` and ``K`` with ``nu`` replaced by ``nu_dot``.

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    nu : sympy.Matrix
        Body velocities ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    nu_dot : sympy.Matrix
        Their rates ``[Udot, ..., Rdot]`` [m/s^2, rad/s^2].
    """
    pi_dot = momentum(mass, nu_dot)
    k_dot = angular_momentum(mass, nu_dot)
    lhs = sp.Matrix.vstack(pi_dot, k_dot) + _gyroscopic(nu, momentum(mass, nu), angular_momentum(mass, nu))
    return sp.expand(lhs - WRENCH)


def equations_of_motion(mass: sp.Matrix = MASS, nu: sp.Matrix = NU, nu_dot: sp.Matrix = NU_DOT,
                        wrench: sp.Matrix = WRENCH) -> sp.Matrix:
    """(6.3) as a residual: ``M nu_dot + K M nu - Q``.

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    nu : sympy.Matrix
        Body velocities ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    nu_dot : sympy.Matrix
        Their rates ``[Udot, ..., Rdot]`` [m/s^2, rad/s^2].
    wrench : sympy.Matrix
        Applied wrench ``[X, Y, Z, L, M, N]`` about the pole, in s [N, N m].
    """
    m = mass_matrix(mass)
    return sp.expand(m * nu_dot + kinematic_matrix(nu) * m * nu - wrench)


def mass_matrix_inverse(mass: sp.Matrix = MASS) -> sp.Matrix:
    """``M^-1`` by block elimination of (6.4); ``M[:3, :3] = m E`` is eliminated first.

    The Schur complement ``D - C A^-1 B`` is the inertia about the centre of mass, ``I + skew(S)^2 / m``,
    positive definite for every physical body.

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    """
    m6 = mass_matrix(mass)
    a, b, c, d = m6[:3, :3], m6[:3, 3:], m6[3:, :3], m6[3:, 3:]
    a_inv = sp.diag(*[1 / a[i, i] for i in range(3)])
    schur = (d - c * a_inv * b).applyfunc(sp.expand)
    schur_inv = schur.adjugate() / schur.det()
    top_left = a_inv + a_inv * b * schur_inv * c * a_inv
    top_right = -a_inv * b * schur_inv
    bottom_left = -schur_inv * c * a_inv
    return sp.Matrix(sp.BlockMatrix([[top_left, top_right], [bottom_left, schur_inv]]))


def nu_dot(mass: sp.Matrix = MASS, nu: sp.Matrix = NU, wrench: sp.Matrix = WRENCH) -> sp.Matrix:
    """Explicit accelerations ``nu_dot = M^-1 (Q - K M nu)`` [m/s^2; rad/s^2] (6.3).

    Solved by the same block elimination as :func:`mass_matrix_inverse`, applied to the right-hand side,
    which keeps the expression small: ``Omega_dot = I_c^-1 (M' - S x F' / m)``, ``V_dot = (F' + S x Omega_dot) / m``
    with ``[F'; M'] = Q - K M nu``.

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    nu : sympy.Matrix
        Body velocities ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    wrench : sympy.Matrix
        Applied wrench ``[X, Y, Z, L, M, N]`` about the pole, in s [N, N m].
    """
    m6 = mass_matrix(mass)
    rhs = wrench - bias(mass, nu)
    a, b, c, d = m6[:3, :3], m6[:3, 3:], m6[3:, :3], m6[3:, 3:]
    a_inv = sp.diag(*[1 / a[i, i] for i in range(3)])
    schur = (d - c * a_inv * b).applyfunc(sp.expand)
    f_red, m_red = sp.Matrix(rhs[:3]), sp.Matrix(rhs[3:])
    w_dot = schur.adjugate() * (m_red - c * a_inv * f_red) / schur.det()
    v_dot = a_inv * (f_red - b * w_dot)
    return sp.Matrix.vstack(v_dot, w_dot)


@dataclass(frozen=True)
class NewtonEuler:
    """The derived Newton–Euler model of section 6, in the symbols of :mod:`derivation.symbols`.

    Attributes
    ----------
    mass_matrix : sympy.Matrix
        ``M`` of (6.4), 6x6.
    kinematic_matrix : sympy.Matrix
        ``K`` of (6.5), 6x6.
    bias : sympy.Matrix
        ``K M nu``, 6x1 [N; N m].
    nu_dot : sympy.Matrix
        Explicit accelerations, 6x1.
    """

    mass_matrix: sp.Matrix
    kinematic_matrix: sp.Matrix
    bias: sp.Matrix
    nu_dot: sp.Matrix


@lru_cache(maxsize=1)
def derive() -> NewtonEuler:
    """Derive the model once per process (cached)."""
    return NewtonEuler(mass_matrix(), kinematic_matrix(), bias(), nu_dot())
