"""Tests of :mod:`derivation.kinematics`: (5.4) and the Euler-rate map (5.6).

Reference values:

* exact identities, proved by reducing polynomials in ``cos``/``sin`` modulo ``sin^2 + cos^2 = 1``;
* the angular velocity read off ``R_s/m(t)`` and its time derivative (``skew(Omega) = -dR/dt R^T``), both
  symbolically and by central finite differences of the numeric matrix (h = 1e-6: truncation ~h^2 = 1e-12,
  rounding ~eps/h = 2e-10, so 1e-7 leaves a wide margin).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import sympy as sp
from trig_identities import assert_identity, trig_normal_form

from derivation import frames, kinematics
from derivation.symbols import ANGLE_RATES, ANGLES, NU, phi, psi, theta


@pytest.fixture(scope="module")
def omega_from_rotation() -> tuple[sp.Matrix, sp.Matrix]:
    """``kinematics.angular_velocity_from_rotation`` (about 10 s of ``simplify``: computed once)."""
    return kinematics.angular_velocity_from_rotation(sp.Symbol("t", real=True))


@pytest.fixture(scope="module")
def e_inv() -> sp.Matrix:
    """``kinematics.euler_rates_matrix_inverse()`` (a ``simplify`` call: computed once)."""
    return kinematics.euler_rates_matrix_inverse()


@pytest.mark.slow
def test_euler_rate_matrix_matches_angular_velocity_from_rotation(omega_from_rotation) -> None:
    # Exact identity: (5.6) E(phi, theta) [phidot, thetadot, psidot] == Omega read off -dR/dt R^T.
    omega, rates = omega_from_rotation
    assert rates == ANGLE_RATES
    assert_identity(omega - kinematics.euler_rates_matrix() * ANGLE_RATES)


def test_euler_rate_matrix_from_rotation_derivative_in_test() -> None:
    # Exact identity, computed here without the module's helper: skew(Omega) = -dR/dt R^T with R = R_s/m(t),
    # using the chain rule dR/dt = sum_k dR/dangle_k * angle_k'.
    r = frames.rotation_s_m()
    r_dot = sp.zeros(3)
    for angle, rate in zip(ANGLES, ANGLE_RATES, strict=True):
        r_dot += r.diff(angle) * rate
    w = -(r_dot * r.T)
    assert_identity(w + w.T)  # skew-symmetric
    omega = sp.Matrix([w[2, 1], w[0, 2], w[1, 0]])
    assert_identity(omega - kinematics.euler_rates_matrix() * ANGLE_RATES)
    # and the printed (5.6) matrix, typed in here from the paper
    printed = sp.Matrix([[1, 0, -sp.sin(theta)],
                         [0, sp.cos(phi), sp.sin(phi) * sp.cos(theta)],
                         [0, -sp.sin(phi), sp.cos(phi) * sp.cos(theta)]])
    assert kinematics.euler_rates_matrix() == printed


def _trajectory(t: float) -> tuple[np.ndarray, np.ndarray]:
    """A smooth angle trajectory ``[phi, theta, psi](t)`` [rad] and its exact derivative [rad/s]."""
    amp = np.array([0.7, 0.5, 2.0])
    freq = np.array([1.3, 0.9, 0.6])
    phase = np.array([0.2, -0.4, 1.1])
    bias = np.array([0.1, -0.2, 0.3])
    angles = bias + amp * np.sin(freq * t + phase)
    rates = amp * freq * np.cos(freq * t + phase)
    return angles, rates


def test_euler_rate_matrix_by_finite_differences() -> None:
    # Independent numeric method: central differences of R_s/m along a smooth trajectory, h = 1e-6, tol 1e-7.
    r_num = sp.lambdify((phi, theta, psi), frames.rotation_s_m(), "numpy")
    e_num = sp.lambdify((phi, theta), kinematics.euler_rates_matrix(), "numpy")
    h = 1e-6
    for t in np.linspace(0.0, 10.0, 41):
        angles, rates = _trajectory(t)
        r = np.asarray(r_num(*angles), dtype=float)
        r_dot = (np.asarray(r_num(*_trajectory(t + h)[0]), dtype=float)
                 - np.asarray(r_num(*_trajectory(t - h)[0]), dtype=float)) / (2 * h)
        w = -r_dot @ r.T
        np.testing.assert_allclose(w, -w.T, rtol=0, atol=1e-7)
        omega_fd = np.array([w[2, 1], w[0, 2], w[1, 0]])
        omega = np.asarray(e_num(angles[0], angles[1]), dtype=float) @ rates
        np.testing.assert_allclose(omega_fd, omega, rtol=0, atol=1e-7)


@pytest.mark.slow  # SymPy simplification of the velocity maps
def test_velocity_map_round_trip() -> None:
    # Exact identity: (5.4) and its inverse, body_velocity(position_rates(v)) == v, and the other way round.
    v = sp.Matrix(NU[:3])
    assert_identity(kinematics.body_velocity(kinematics.position_rates(v)) - v)
    xdot = sp.Matrix(sp.symbols("xdot_f ydot_f zdot_f", real=True))
    assert_identity(kinematics.position_rates(kinematics.body_velocity(xdot)) - xdot)
    # The default argument is [U, V, W].
    assert kinematics.position_rates() == kinematics.position_rates(v)


def test_velocity_map_level_base_forward_motion() -> None:
    # Analytic: on a level base with a cart pitched by theta (no roll, no yaw), moving at U along its own x axis,
    # the ground velocity is U [cos theta, 0, -sin theta] (z down: nose-up pitch climbs).
    u = sp.Symbol("u", real=True)
    rates = kinematics.position_rates(sp.Matrix([u, 0, 0])).subs(
        {phi: 0, psi: 0, frames.PHI_MF: 0, frames.THETA_MF: 0})
    assert rates == sp.Matrix([u * sp.cos(theta), 0, -u * sp.sin(theta)])


def test_euler_rates_matrix_inverse(e_inv: sp.Matrix) -> None:
    # Exact identity: E E^-1 = E^-1 E = identity (away from cos(theta) = 0).
    e = kinematics.euler_rates_matrix()
    assert_identity(e * e_inv - sp.eye(3))
    assert_identity(e_inv * e - sp.eye(3))
    # euler_rates() is that inverse applied to [P, Q, R].
    assert (kinematics.euler_rates() - e_inv * sp.Matrix(NU[3:])).applyfunc(sp.expand) == sp.zeros(3, 1)
    # Numerically too, at random admissible angles (1e-12: entries of size 1/cos(theta) <= ~3).
    rng = np.random.default_rng(5)
    e_num = sp.lambdify((phi, theta), e, "numpy")
    e_inv_num = sp.lambdify((phi, theta), e_inv, "numpy")
    for _ in range(50):
        roll, pitch = rng.uniform(-np.pi, np.pi), rng.uniform(-1.2, 1.2)
        prod = np.asarray(e_num(roll, pitch), dtype=float) @ np.asarray(e_inv_num(roll, pitch), dtype=float)
        np.testing.assert_allclose(prod, np.eye(3), rtol=0, atol=1e-12)


def test_euler_rate_matrix_is_singular_at_gimbal_lock() -> None:
    # Analytic: det E = cos(theta), zero at theta = +-90 deg (the documented singularity).
    assert trig_normal_form(kinematics.euler_rates_matrix().det() - sp.cos(theta)) == 0


def test_state_derivative_kinematics(e_inv: sp.Matrix) -> None:
    sd = kinematics.state_derivative_kinematics()
    assert sd.shape == (6, 1)
    assert sd[:3, 0] == kinematics.position_rates()
    assert (sd[3:, 0] - e_inv * sp.Matrix(NU[3:])).applyfunc(sp.expand) == sp.zeros(3, 1)


@pytest.mark.parametrize("pitch", [math.pi / 2, -math.pi / 2, math.radians(89.95), -math.radians(89.95),
                                   math.pi, float("nan"), float("inf")])
def test_check_pitch_rejects_near_singularity(pitch: float) -> None:
    with pytest.raises(ValueError, match=re.escape(f"theta = {pitch!r} rad")):
        kinematics.check_pitch(pitch)


def test_check_pitch_names_the_quantity() -> None:
    with pytest.raises(ValueError, match=r"theta_cart = 1\.5707"):
        kinematics.check_pitch(math.pi / 2, name="theta_cart")


@pytest.mark.parametrize("pitch", [0.0, 0.3, -0.3, math.radians(89.8)])
def test_check_pitch_accepts_admissible_values(pitch: float) -> None:
    # Returns None and raises nothing below the 89.9 deg guard.
    assert kinematics.check_pitch(pitch) is None
    assert kinematics.PITCH_LIMIT_RAD == pytest.approx(math.radians(89.9), rel=1e-15)
