"""Tests of :mod:`derivation.newton_euler`: (6.1)-(6.5) about an arbitrary body-fixed pole.

Reference values:

* exact identities: ``K M nu = [Omega x Pi; Omega x K + V x Pi]`` with ``Pi`` and ``K`` built here from their
  definitions; ``M^-1 M = E`` in exact rational arithmetic; ``nu_dot`` solving (6.3) exactly;
* an independent computation: momentum and angular momentum of a cloud of point masses, summed particle by
  particle, against ``M nu`` (1e-12 relative, rounding of sums of ~10 terms);
* physical properties: ``M`` symmetric positive definite for every physical body (hypothesis);
* analytic conservation laws of a torque-free body integrated for 10 s with DOP853 at rtol = atol = 1e-13:
  momentum, angular momentum about the ground origin and kinetic energy to 1e-9 relative, and the centre of
  mass in uniform straight motion.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from derivation import frames, kinematics, newton_euler
from derivation.symbols import MASS, NU, NU_DOT, STATE, WRENCH, phi, psi, theta

RNG_SEED = 61


# --------------------------------------------------------------------------------------------- helpers


def physical_mass_properties(mass: float, r_c: np.ndarray, principal: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Mass properties about the pole ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` of a rigid body.

    Parameters
    ----------
    mass : float
        Mass [kg], positive.
    r_c : numpy.ndarray
        Centre of mass seen from the pole, in the body frame [m], shape (3,).
    principal : numpy.ndarray
        Central principal moments of inertia [kg m^2], shape (3,).
    rot : numpy.ndarray
        Rotation from the principal axes to the body axes, shape (3, 3).

    Returns
    -------
    numpy.ndarray
        Shape (10,): ``S = m r_c`` and the inertia about the pole by the parallel-axis theorem,
        ``I_O = I_G + m (|r_c|^2 E - r_c r_c^T)``, with the sign convention of (6.4).
    """
    i_g = rot @ np.diag(principal) @ rot.T
    i_o = i_g + mass * (r_c @ r_c * np.eye(3) - np.outer(r_c, r_c))
    return np.array([mass, *(mass * r_c), i_o[0, 0], i_o[1, 1], i_o[2, 2], -i_o[0, 1], -i_o[0, 2], -i_o[1, 2]])


def inertia_about_pole(props: np.ndarray) -> np.ndarray:
    """Inertia tensor ``[[I_x, -I_xy, -I_xz], [-I_xy, I_y, -I_yz], [-I_xz, -I_yz, I_z]]`` from 10 properties."""
    _, _, _, _, ix, iy, iz, ixy, ixz, iyz = props
    return np.array([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]])


def random_body(rng: np.random.Generator) -> np.ndarray:
    """A random physical body: 1-100 kg, |r_c| <= 2 m, radii of gyration 0.05-2 m, random principal axes."""
    mass = rng.uniform(1.0, 100.0)
    r_c = rng.normal(size=3)
    r_c *= rng.uniform(0.0, 2.0) / np.linalg.norm(r_c)
    a, b = mass * rng.uniform(0.05, 2.0, size=2) ** 2
    c = abs(a - b) + rng.uniform(0.01, 0.99) * (a + b - abs(a - b))
    rot = Rotation.random(random_state=rng).as_matrix()
    return physical_mass_properties(mass, r_c, np.array([a, b, c]), rot)


@cache
def numeric(name: str) -> Callable:
    """Lambdified forms of the module's expressions, built once per process.

    Parameters
    ----------
    name : str
        ``"M"`` (mass), ``"M_inv"`` (mass), ``"nu_dot"`` (mass, nu, wrench), ``"eom"`` (mass, nu, nu_dot,
        wrench) or ``"bias"`` (mass, nu).

    Returns
    -------
    callable
        Takes the arguments as flat sequences, returns a numpy array.
    """
    args = {"M": [MASS], "M_inv": [MASS], "nu_dot": [MASS, NU, WRENCH], "eom": [MASS, NU, NU_DOT, WRENCH],
            "bias": [MASS, NU]}[name]
    expr = {"M": newton_euler.mass_matrix, "M_inv": newton_euler.mass_matrix_inverse, "nu_dot": newton_euler.nu_dot,
            "eom": newton_euler.equations_of_motion, "bias": newton_euler.bias}[name]()
    f = sp.lambdify([list(a) for a in args], expr, "numpy", cse=True)
    return lambda *xs: np.asarray(f(*xs), dtype=float).squeeze()


def momenta_by_definition(props: sp.Matrix, nu: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """Momentum and angular momentum about the pole from their definitions (section 6).

    Parameters
    ----------
    props : sympy.Matrix
        The 10 mass properties.
    nu : sympy.Matrix
        ``[U, V, W, P, Q, R]``.

    Returns
    -------
    tuple of sympy.Matrix
        ``Pi = integral (V + Omega x r) dm = m V + Omega x S`` and
        ``K = integral r x (V + Omega x r) dm = S x V + I Omega``.
    """
    m, sx, sy, sz, ix, iy, iz, ixy, ixz, iyz = props
    s = sp.Matrix([sx, sy, sz])
    inertia = sp.Matrix([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]])
    v, w = sp.Matrix(nu[:3]), sp.Matrix(nu[3:])
    return m * v + w.cross(s), s.cross(v) + inertia * w


# -------------------------------------------------------------------------------------------- M, (6.4)


@settings(max_examples=200, deadline=None)
@given(
    mass=st.floats(0.1, 1000.0),
    r_dir=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
    r_norm=st.floats(0.0, 2.0),
    gyration=st.tuples(st.floats(0.01, 2.0), st.floats(0.01, 2.0)),
    frac=st.floats(0.01, 0.99),
    quat=st.tuples(*[st.floats(-1.0, 1.0)] * 4),
)
def test_mass_matrix_symmetric_positive_definite(mass, r_dir, r_norm, gyration, frac, quat) -> None:
    # Physical property: M is symmetric (exactly) and positive definite (all eigenvalues > 0) for every body
    # with m > 0 and central moments a, b, c > 0 satisfying the triangle inequalities.
    r_dir, quat = np.array(r_dir), np.array(quat)
    assume(np.linalg.norm(r_dir) > 1e-3 and np.linalg.norm(quat) > 1e-3)
    r_c = r_norm * r_dir / np.linalg.norm(r_dir)
    a, b = mass * np.array(gyration) ** 2
    c = abs(a - b) + frac * (a + b - abs(a - b))
    assert a + b > c and b + c > a and c + a > b
    rot = Rotation.from_quat(quat / np.linalg.norm(quat)).as_matrix()
    m6 = numeric("M")(physical_mass_properties(mass, r_c, np.array([a, b, c]), rot))
    assert np.array_equal(m6, m6.T)
    assert np.linalg.eigvalsh(m6).min() > 0


def test_mass_matrix_times_nu_is_momentum_of_point_masses() -> None:
    # Independent computation: Pi = sum m_i v_i and K = sum r_i x m_i v_i with v_i = V + Omega x r_i, for a cloud
    # of 8 point masses, whose mass properties are summed in the same way. 1e-12 relative.
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        mi = rng.uniform(0.1, 5.0, size=8)
        ri = rng.uniform(-1.0, 1.0, size=(8, 3)) + rng.uniform(-1.0, 1.0, size=3)
        i_o = sum(m * (r @ r * np.eye(3) - np.outer(r, r)) for m, r in zip(mi, ri, strict=True))
        s = mi @ ri
        props = np.array([mi.sum(), *s, i_o[0, 0], i_o[1, 1], i_o[2, 2], -i_o[0, 1], -i_o[0, 2], -i_o[1, 2]])
        nu = rng.normal(size=6)
        vi = nu[:3] + np.cross(nu[3:], ri)
        pi = mi @ vi
        k = np.sum(mi[:, None] * np.cross(ri, vi), axis=0)
        h = numeric("M")(props) @ nu
        expected = np.concatenate([pi, k])
        np.testing.assert_allclose(h, expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_mass_matrix_is_jacobian_of_momenta() -> None:
    # Exact identity: [Pi; K] is linear in nu, so M nu = [Pi; K] with Pi, K from their definitions.
    pi, k = momenta_by_definition(MASS, NU)
    assert (newton_euler.mass_matrix() * NU - sp.Matrix.vstack(pi, k)).applyfunc(sp.expand) == sp.zeros(6, 1)
    assert (newton_euler.momentum() - pi).applyfunc(sp.expand) == sp.zeros(3, 1)
    assert (newton_euler.angular_momentum() - k).applyfunc(sp.expand) == sp.zeros(3, 1)
    # Block structure of (6.4): m E top left, symmetric.
    m6 = newton_euler.mass_matrix()
    assert m6[:3, :3] == MASS[0] * sp.eye(3)
    assert m6 == m6.T


# --------------------------------------------------------------------------------- K and the bias, (6.5)


def test_bias_is_gyroscopic_terms_of_momentum_laws() -> None:
    # Exact identity: K M nu = [Omega x Pi; Omega x K + V x Pi], (6.1)-(6.3), Pi and K built here.
    pi, k = momenta_by_definition(MASS, NU)
    v, w = sp.Matrix(NU[:3]), sp.Matrix(NU[3:])
    expected = sp.Matrix.vstack(w.cross(pi), w.cross(k) + v.cross(pi))
    km_nu = newton_euler.kinematic_matrix() * newton_euler.mass_matrix() * NU
    assert (km_nu - expected).applyfunc(sp.expand) == sp.zeros(6, 1)
    assert (newton_euler.bias() - expected).applyfunc(sp.expand) == sp.zeros(6, 1)


def test_kinematic_matrix_structure() -> None:
    # Exact: K = [[skew(Omega), 0], [skew(V), skew(Omega)]] (the cross products of (6.1), (6.2)).
    v, w = sp.Matrix(NU[:3]), sp.Matrix(NU[3:])

    def skew(a: sp.Matrix) -> sp.Matrix:
        return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])

    expected = sp.Matrix(sp.BlockMatrix([[skew(w), sp.zeros(3)], [skew(v), skew(w)]]))
    assert newton_euler.kinematic_matrix() == expected


def test_body_frame_laws_equal_equations_of_motion() -> None:
    # Exact: (6.1)-(6.2) written out are (6.3) M nu_dot + K M nu - Q.
    diff = newton_euler.body_frame_laws() - newton_euler.equations_of_motion()
    assert diff.applyfunc(sp.expand) == sp.zeros(6, 1)


def test_derive_bundles_the_model() -> None:
    model = newton_euler.derive()
    assert model is newton_euler.derive()  # cached
    assert model.mass_matrix == newton_euler.mass_matrix()
    assert model.kinematic_matrix == newton_euler.kinematic_matrix()
    assert model.nu_dot.shape == (6, 1) and model.bias.shape == (6, 1)


# ----------------------------------------------------------------------------------------- M^-1, nu_dot


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_mass_matrix_inverse_numerically() -> None:
    # M^-1 M = E at 100 random physical bodies to 1e-10, and M^-1 against numpy.linalg.inv (another method) to
    # 1e-10 relative; the bodies have cond(M) < ~1e4, so rounding stays ~1e-12.
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(100):
        props = random_body(rng)
        m6, m6_inv = numeric("M")(props), numeric("M_inv")(props)
        np.testing.assert_allclose(m6_inv @ m6, np.eye(6), rtol=0, atol=1e-10)
        ref = np.linalg.inv(m6)
        np.testing.assert_allclose(m6_inv, ref, rtol=0, atol=1e-10 * np.abs(ref).max())


def test_mass_matrix_inverse_exact_at_rational_bodies() -> None:
    # Exact identity in rational arithmetic: M^-1 M = E at two bodies with rational properties (general S and
    # products of inertia; the parallel-axis shift keeps them physical).
    m6, m6_inv = newton_euler.mass_matrix(), newton_euler.mass_matrix_inverse()
    bodies = [
        [3, 1, -2, 1, 5, 6, 7, sp.Rational(1, 2), sp.Rational(-1, 3), sp.Rational(1, 4)],
        [sp.Rational(7, 2), sp.Rational(-1, 5), sp.Rational(2, 3), 0, 2, 3, 4, 0, sp.Rational(1, 7), -1],
    ]
    for values in bodies:
        point = dict(zip(MASS, values, strict=True))
        assert m6_inv.xreplace(point) * m6.xreplace(point) == sp.eye(6)


def test_mass_matrix_inverse_symbolic_diagonal_inertia() -> None:
    # Exact identity: with the pole at the centre of mass (S = 0) and principal axes, M^-1 M = E symbolically
    # and M^-1 = diag(1/m, 1/m, 1/m, 1/I_x, 1/I_y, 1/I_z).
    m, _, _, _, ix, iy, iz, _, _, _ = MASS
    simple = sp.Matrix([m, 0, 0, 0, ix, iy, iz, 0, 0, 0])
    m6, m6_inv = newton_euler.mass_matrix(simple), newton_euler.mass_matrix_inverse(simple)
    assert (m6_inv * m6).applyfunc(sp.cancel) == sp.eye(6)
    assert m6_inv.applyfunc(sp.cancel) == sp.diag(1 / m, 1 / m, 1 / m, 1 / ix, 1 / iy, 1 / iz)


def test_nu_dot_solves_equations_of_motion_numerically() -> None:
    # Substituting nu_dot into (6.3) leaves a zero residual: 1e-9 relative to the size of the terms; nu_dot also
    # equals numpy.linalg.solve(M, Q - K M nu), another method, to 1e-9 relative.
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(100):
        props = random_body(rng)
        nu = rng.normal(scale=[10, 1, 1, 3, 3, 3])
        wrench = rng.normal(scale=100.0, size=6)
        acc = numeric("nu_dot")(props, nu, wrench)
        residual = numeric("eom")(props, nu, acc, wrench)
        m6, bias = numeric("M")(props), numeric("bias")(props, nu)
        size = max(np.abs(wrench).max(), np.abs(bias).max(), np.abs(m6 @ acc).max())
        assert np.abs(residual).max() <= 1e-9 * size
        ref = np.linalg.solve(m6, wrench - bias)
        np.testing.assert_allclose(acc, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_nu_dot_solves_equations_of_motion_exactly() -> None:
    # Exact identity at a rational point (all 22 other symbols rational): residual of (6.3) is exactly zero.
    values = [2, 1, -1, sp.Rational(1, 2), 4, 5, 6, sp.Rational(1, 3), -sp.Rational(1, 5), sp.Rational(1, 7)]
    point = dict(zip(MASS, values, strict=True))
    point |= dict(zip(NU, [3, -1, 2, sp.Rational(1, 2), -2, 1], strict=True))
    point |= dict(zip(WRENCH, [10, -3, 7, 1, sp.Rational(-5, 2), 4], strict=True))
    acc = newton_euler.nu_dot().xreplace(point)
    residual = newton_euler.equations_of_motion(nu_dot=acc).xreplace(point)
    assert residual == sp.zeros(6, 1)


# ------------------------------------------------------------------------------ torque-free rigid body


@pytest.fixture(scope="module")
def torque_free_run() -> dict:
    """The 12-state ODE of a torque-free body on a level base, integrated for 10 s (DOP853, 1e-13)."""
    level = {frames.THETA_MF: 0, frames.PHI_MF: 0}
    xdot = sp.Matrix.vstack(kinematics.position_rates().subs(level), kinematics.euler_rates(),
                            newton_euler.nu_dot(MASS, NU, sp.zeros(6, 1)))
    f = sp.lambdify([list(STATE), list(MASS)], list(xdot), "numpy", cse=True)
    # Asymmetric body: 12 kg, central moments 2.0, 3.1, 4.4 kg m^2 about axes turned ~0.3 rad from the body axes
    # (non-zero products), pole 0.30 m from the centre of mass.
    mass, r_c = 12.0, np.array([0.2, -0.15, 0.17])
    rot = Rotation.from_euler("xyz", [0.25, -0.15, 0.3]).as_matrix()
    props = physical_mass_properties(mass, r_c, np.array([2.0, 3.1, 4.4]), rot)
    # Large spin (6 rad/s) about an axis between the principal axes, mostly the major one, so that the body
    # nutates but does not tumble: the pitch stays far from the (5.6) singularity.
    x0 = np.array([0.0, 0.0, 0.0, 0.05, -0.03, 0.0, 1.5, -0.4, 0.3, 0.8, -0.6, 6.0])
    sol = solve_ivp(lambda _t, x: np.asarray(f(x, props), dtype=float), (0.0, 10.0), x0, method="DOP853",
                    rtol=1e-13, atol=1e-13, dense_output=True)
    assert sol.success, sol.message
    ts = np.linspace(0.0, 10.0, 1001)
    return {"props": props, "r_c": r_c, "t": ts, "x": sol.sol(ts).T, "sol": sol}


def _invariants(x: np.ndarray, props: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Inertial momentum ``Pi_f``, angular momentum about the ground origin ``H`` and kinetic energy ``T``.

    Parameters
    ----------
    x : numpy.ndarray
        The 12-state.
    props : numpy.ndarray
        The 10 mass properties.

    Returns
    -------
    tuple
        ``Pi_f = R_f/s Pi``, ``H = r_O x Pi_f + R_f/s K`` with ``R_f/s = R_s/f^T`` (level base: ``R_s/m^T``),
        and ``T = 1/2 nu^T M nu``.
    """
    r_o, angles, nu = x[:3], x[3:6], x[6:]
    r_f_s = _rotation_s_m(*angles).T
    s = props[1:4]
    pi = props[0] * nu[:3] + np.cross(nu[3:], s)
    k = np.cross(s, nu[:3]) + inertia_about_pole(props) @ nu[3:]
    pi_f = r_f_s @ pi
    return pi_f, np.cross(r_o, pi_f) + r_f_s @ k, 0.5 * nu @ numeric("M")(props) @ nu


_ROT = sp.lambdify((phi, theta, psi), frames.rotation_s_m(), "numpy")


def _rotation_s_m(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return np.asarray(_ROT(roll, pitch, yaw), dtype=float)


def test_torque_free_body_stays_away_from_gimbal_lock(torque_free_run) -> None:
    # Precondition of the conservation checks: |theta| < 45 deg throughout (far from 90 deg), and the body
    # really spins (psi turns many times) and nutates (roll and pitch vary by several degrees).
    x = torque_free_run["x"]
    assert np.abs(x[:, 4]).max() < np.radians(45.0)
    assert x[-1, 5] - x[0, 5] > 8 * np.pi
    assert np.ptp(x[:, 3]) > np.radians(5.0) and np.ptp(x[:, 4]) > np.radians(5.0)


def test_torque_free_body_conserves_momenta_and_energy(torque_free_run) -> None:
    # Analytic: without external wrench, Pi_f, H about the ground origin and T are constant; 1e-9 relative.
    props, xs = torque_free_run["props"], torque_free_run["x"]
    pi0, h0, t0 = _invariants(xs[0], props)
    for x in xs[1:]:
        pi_f, h, t = _invariants(x, props)
        assert np.linalg.norm(pi_f - pi0) <= 1e-9 * np.linalg.norm(pi0)
        assert np.linalg.norm(h - h0) <= 1e-9 * np.linalg.norm(h0)
        assert abs(t - t0) <= 1e-9 * t0


def test_torque_free_centre_of_mass_moves_uniformly(torque_free_run) -> None:
    # Analytic: the centre of mass r_G = r_O + R_f/s r_c moves at the constant Pi_f / m; 1e-9 relative to the
    # distance travelled, although the pole itself moves on a wobbling path.
    props, r_c, ts, xs = torque_free_run["props"], torque_free_run["r_c"], torque_free_run["t"], torque_free_run["x"]
    pi0, _, _ = _invariants(xs[0], props)
    r_g = np.array([x[:3] + _rotation_s_m(*x[3:6]).T @ r_c for x in xs])
    expected = r_g[0] + np.outer(ts, pi0 / props[0])
    np.testing.assert_allclose(r_g, expected, rtol=0, atol=1e-9 * np.linalg.norm(expected[-1] - expected[0]))
    # the pole does not move uniformly: its deviation from a straight line is of the order of |r_c|
    pole_dev = xs[:, :3] - xs[0, :3] - np.outer(ts, pi0 / props[0])
    assert np.abs(pole_dev).max() > 0.1
