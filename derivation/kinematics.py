"""Kinematic constraints of section 5: (5.4) linear and (5.6) angular.

(5.4) maps the rates of the pole's position in frame f to the body velocities ``[U, V, W]``; (5.6) maps the
quasi-Euler angle rates ``[phidot, thetadot, psidot]`` to the body angular velocity ``[P, Q, R]``. Both are
derived here from the rotation matrices of :mod:`derivation.frames`, not typed in.

Singularity: the inverse of (5.6) divides by ``cos(theta)``; it does not exist at ``theta = +-90 deg``
(gimbal lock). :func:`check_pitch` guards numeric inputs, and the simulator stops a run whose pitch comes
within :data:`PITCH_LIMIT_RAD` of it. A levitating cart pitches by a few degrees, far from it.
"""

from __future__ import annotations

import math
from functools import cache

import sympy as sp

from catapult.contract.model import PITCH_LIMIT_RAD
from derivation.frames import elementary, rotation_s_f, rotation_s_m
from derivation.symbols import ANGLE_RATES, ANGLES, NU, phi, theta

__all__ = [
    "PITCH_LIMIT_RAD",
    "angular_velocity_from_rotation",
    "body_velocity",
    "check_pitch",
    "euler_rates",
    "euler_rates_matrix",
    "euler_rates_matrix_inverse",
    "position_rates",
    "state_derivative_kinematics",
]



def body_velocity(position_rates: sp.Matrix) -> sp.Matrix:
    """(5.4): ``[U, V, W] = R_s/m R_m/f [xdot_f, ydot_f, zdot_f]`` [m/s].

    Parameters
    ----------
    position_rates : sympy.Matrix
        ``[xdot_f, ydot_f, zdot_f]`` [m/s].
    """
    return rotation_s_f() * position_rates


def position_rates(velocity_body: sp.Matrix | None = None) -> sp.Matrix:
    """Inverse of (5.4): ``[xdot_f, ydot_f, zdot_f] = (R_s/m R_m/f)^T [U, V, W]`` [m/s].

    Parameters
    ----------
    velocity_body : sympy.Matrix, optional
        ``[U, V, W]`` [m/s] (the state's symbols by default).
    """
    v = NU[:3, 0] if velocity_body is None else velocity_body
    return rotation_s_f().T * v


def euler_rates_matrix(roll: sp.Expr = phi, pitch: sp.Expr = theta) -> sp.Matrix:
    """The matrix of (5.6), derived by summing the three elementary angular velocities.

    ``Omega = phidot e_1 + R_1(phi) thetadot e_2 + R_1(phi) R_2(theta) psidot e_3`` in frame s: roll acts in
    s itself, pitch in the intermediate frame after roll is undone, yaw in the frame m.

    Parameters
    ----------
    roll, pitch : sympy.Expr
        phi and theta [rad].
    """
    e = sp.eye(3)
    r1 = elementary(1, roll)
    return sp.Matrix.hstack(e[:, 0], r1 * e[:, 1], r1 * elementary(2, pitch) * e[:, 2])


@cache
def euler_rates_matrix_inverse(roll: sp.Expr = phi, pitch: sp.Expr = theta) -> sp.Matrix:
    """Inverse of the matrix of (5.6): angle rates from ``[P, Q, R]``. Singular at ``cos(theta) = 0``.

    Taken as adjugate over determinant; the determinant simplifies to ``cos(theta)``.
    """
    e = euler_rates_matrix(roll, pitch)
    return (e.adjugate() / sp.trigsimp(e.det())).applyfunc(sp.trigsimp)


def euler_rates(omega: sp.Matrix | None = None) -> sp.Matrix:
    """``[phidot, thetadot, psidot]`` from the body angular velocity ``[P, Q, R]`` [rad/s] (inverse (5.6)).

    Parameters
    ----------
    omega : sympy.Matrix, optional
        ``[P, Q, R]`` [rad/s] (the state's symbols by default).
    """
    w = NU[3:, 0] if omega is None else omega
    return euler_rates_matrix_inverse() * w


def angular_velocity_from_rotation(t: sp.Symbol) -> tuple[sp.Matrix, sp.Matrix]:
    """Body angular velocity from ``R_s/m(t)`` and its time derivative, the independent check of (5.6).

    For a direction-cosine matrix ``R`` of a frame turning at ``Omega`` (components in that frame),
    ``dR/dt = -skew(Omega) R``, so ``skew(Omega) = -dR/dt R^T``.

    Parameters
    ----------
    t : sympy.Symbol
        Time, the variable the angles depend on.

    Returns
    -------
    omega, rates
        ``[P, Q, R]`` read off ``-dR/dt R^T`` in terms of the angle functions of ``t``, and the vector of
        those angles' derivatives, so a caller can substitute them.
    """
    angles_t = [sp.Function(str(a))(t) for a in ANGLES]
    r = rotation_s_m(*angles_t)
    w = -(r.diff(t) * r.T)
    w = w.applyfunc(sp.simplify)
    omega = sp.Matrix([w[2, 1], w[0, 2], w[1, 0]])
    rates = sp.Matrix([a.diff(t) for a in angles_t])
    subs = {**{a_t.diff(t): rate for a_t, rate in zip(angles_t, ANGLE_RATES, strict=True)},
            **{a_t: a for a_t, a in zip(angles_t, ANGLES, strict=True)}}
    return omega.subs(subs), rates.subs(subs)


def state_derivative_kinematics() -> sp.Matrix:
    """The kinematic half of the 12-state ODE: ``[xdot_f, ydot_f, zdot_f, phidot, thetadot, psidot]``."""
    return sp.Matrix.vstack(position_rates(), euler_rates())


def check_pitch(pitch_rad: float, *, name: str = "theta") -> None:
    """Raise ``ValueError`` when a numeric pitch is at or beyond the (5.6) singularity guard.

    Parameters
    ----------
    pitch_rad : float
        Pitch angle [rad].
    name : str
        Name of the quantity, for the message.
    """
    if not math.isfinite(pitch_rad) or abs(pitch_rad) >= PITCH_LIMIT_RAD:
        raise ValueError(
            f"{name} = {float(pitch_rad)!r} rad: expected |{name}| < {PITCH_LIMIT_RAD:.6f} rad (89.9 deg); the "
            "Euler-rate map (5.6) is singular at +-90 deg"
        )
