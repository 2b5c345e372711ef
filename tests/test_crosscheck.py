"""Tests of :mod:`derivation.crosscheck`: Kane's equations of the free body against (6.1)-(6.5).

Reference values:

* exact symbolic identities against references built here by hand from the definitions of section 6,
  momentum ``Pi = m V + Omega x S`` and angular momentum ``K = S x V + I Omega``: the mass matrix (6.4)
  (printed with an erratum, see :func:`test_kane_mass_matrix_shows_the_6_4_misprint`), the gyroscopic terms
  ``K M nu`` of (6.5), the central inertia (parallel-axis theorem) and Euler's equations at the centre of mass;
* an independent computation: :func:`derivation.newton_euler.nu_dot` (momentum laws, block elimination)
  against Kane's equations (virtual power, sympy's LU solve), symbolically and at 60 random physical bodies
  to 1e-12 relative;
* a physical property: the gyroscopic terms do no work.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np
import pytest
import sympy as sp

from derivation.crosscheck import (
    MechanicsResult,
    central_inertia,
    mechanics_equations,
    mechanics_nu_dot_numeric,
)
from derivation.symbols import MASS, NU, NU_DOT, WRENCH

RNG_SEED = 20240613
#: Generators of the polynomial ring in which the symbolic identities are checked.
GENS = (*MASS, *NU, *WRENCH)

m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz = MASS
U, V, W, P, Q, R = NU
S_VEC = sp.Matrix([S_x, S_y, S_z])
I_O = sp.Matrix([[I_x, -I_xy, -I_xz], [-I_xy, I_y, -I_yz], [-I_xz, -I_yz, I_z]])
V_VEC = sp.Matrix([U, V, W])
OMEGA = sp.Matrix([P, Q, R])
FORCE = sp.Matrix(WRENCH[:3])
TORQUE = sp.Matrix(WRENCH[3:])


# --------------------------------------------------------------------------------------------- references


def expected_mass_matrix() -> sp.Matrix:
    """``M`` of (6.4) as it follows from ``Pi = m V + Omega x S`` and ``K = S x V + I Omega``, typed by hand.

    Row 2, column 6 is ``S_x`` (the paper prints ``S_z``).
    """
    return sp.Matrix(
        [
            [m, 0, 0, 0, S_z, -S_y],
            [0, m, 0, -S_z, 0, S_x],
            [0, 0, m, S_y, -S_x, 0],
            [0, -S_z, S_y, I_x, -I_xy, -I_xz],
            [S_z, 0, -S_x, -I_xy, I_y, -I_yz],
            [-S_y, S_x, 0, -I_xz, -I_yz, I_z],
        ]
    )


def expected_k_matrix() -> sp.Matrix:
    """``K`` of (6.5), typed by hand: ``K [Pi; K] = [Omega x Pi; Omega x K + V x Pi]`` (6.1), (6.2)."""
    return sp.Matrix(
        [
            [0, -R, Q, 0, 0, 0],
            [R, 0, -P, 0, 0, 0],
            [-Q, P, 0, 0, 0, 0],
            [0, -W, V, 0, -R, Q],
            [W, 0, -U, R, 0, -P],
            [-V, U, 0, -Q, P, 0],
        ]
    )


def momenta() -> sp.Matrix:
    """``[Pi; K]`` from the definitions of section 6, with sympy's own cross product."""
    pi = m * V_VEC + OMEGA.cross(S_VEC)
    k = S_VEC.cross(V_VEC) + I_O * OMEGA
    return sp.Matrix.vstack(pi, k)


def is_zero_polynomial(expr: sp.Expr) -> bool:
    """Exact zero test of a polynomial in ``GENS`` (expanded canonical form)."""
    return sp.Poly(expr, *GENS).is_zero


def physical_body(rng: np.random.Generator) -> np.ndarray:
    """Random mass properties about the pole of a physically possible rigid body.

    Mass in [1, 50] kg; centre of mass anywhere within 1.5 m of the pole; central principal moments
    ``a = p_y + p_z``, ``b = p_x + p_z``, ``c = p_x + p_y`` from positive second moments ``p_i`` of the mass
    distribution (so a, b, c satisfy the triangle inequalities), in axes rotated by a random rotation
    ``R`` (QR of a Gaussian matrix, det +1): ``I_G = R diag(a, b, c) R^T``, shifted to the pole by the
    parallel-axis theorem ``I_O = I_G + m (|r_c|^2 E - r_c r_c^T)``.

    Returns
    -------
    numpy.ndarray
        Shape (10,), ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` with the signs of (6.4).
    """
    mass = rng.uniform(1.0, 50.0)
    r_c = rng.uniform(-1.5, 1.5, size=3) / np.sqrt(3.0)
    p = mass * rng.uniform(0.02, 1.0, size=3)
    a, b, c = p[1] + p[2], p[0] + p[2], p[0] + p[1]
    rot, upper = np.linalg.qr(rng.normal(size=(3, 3)))
    rot = rot @ np.diag(np.sign(np.diag(upper)))
    if np.linalg.det(rot) < 0:
        rot[:, 0] = -rot[:, 0]
    i_g = rot @ np.diag([a, b, c]) @ rot.T
    i_o = i_g + mass * ((r_c @ r_c) * np.eye(3) - np.outer(r_c, r_c))
    return np.array(
        [mass, *(mass * r_c), i_o[0, 0], i_o[1, 1], i_o[2, 2], -i_o[0, 1], -i_o[0, 2], -i_o[1, 2]]
    )


def random_state(rng: np.random.Generator, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Random ``nu`` [m/s, rad/s] and wrench [N, N m], scaled like a launch (tens of m/s, a few g)."""
    nu = rng.normal(scale=[30.0, 3.0, 3.0, 2.0, 2.0, 2.0])
    wrench = mass * rng.normal(scale=[30.0, 10.0, 10.0, 10.0, 10.0, 10.0])
    return nu, wrench


@cache
def mechanics() -> MechanicsResult:
    return mechanics_equations()


@cache
def newton_euler_nu_dot() -> sp.Matrix:
    from derivation import newton_euler

    return newton_euler.nu_dot(mass=MASS, nu=NU, wrench=WRENCH)


@cache
def lambdified(which: str) -> Callable[..., np.ndarray]:
    expr = newton_euler_nu_dot() if which == "newton_euler" else mechanics().nu_dot
    return sp.lambdify((list(MASS), list(NU), list(WRENCH)), expr, modules="numpy", cse=True)


# --------------------------------------------------------------------------------------------- (6.4)


def test_hand_typed_references_follow_from_the_momenta() -> None:
    """The hand-typed (6.4) is the Jacobian of ``[Pi; K]``; the hand-typed (6.5) gives (6.1), (6.2)."""
    h = momenta()
    assert (h.jacobian(NU) - expected_mass_matrix()).is_zero_matrix
    pi, k = sp.Matrix(h[:3]), sp.Matrix(h[3:])
    gyro = sp.Matrix.vstack(OMEGA.cross(pi), OMEGA.cross(k) + V_VEC.cross(pi))
    assert (expected_k_matrix() * h - gyro).applyfunc(sp.expand).is_zero_matrix


def test_kane_mass_matrix_equals_6_4() -> None:
    """Kane's mass matrix in the speeds U..R is ``M`` of (6.4), exactly."""
    result = mechanics()
    assert result.speeds == NU
    assert result.speed_derivatives == NU_DOT
    diff = sp.simplify(result.mass_matrix - expected_mass_matrix())
    assert diff == sp.zeros(6, 6)


def test_kane_mass_matrix_shows_the_6_4_misprint() -> None:
    """(6.4) prints ``S_z`` in row 2, column 6; the momentum ``Pi_y = m V + R S_x - P S_z`` needs ``S_x``."""
    entry = mechanics().mass_matrix[1, 5]
    assert entry == S_x
    assert entry != S_z


def test_kane_mass_matrix_is_the_kinetic_energy_hessian() -> None:
    """``T = nu^T M nu / 2`` with ``T`` summed from the centre-of-mass motion and the central inertia."""
    r_c = S_VEC / m
    v_g = V_VEC + OMEGA.cross(r_c)
    energy = (m * v_g.dot(v_g) + (OMEGA.T * central_inertia() * OMEGA)[0, 0]) / 2
    hessian = sp.hessian(sp.expand(energy), NU)
    assert (hessian - mechanics().mass_matrix).applyfunc(sp.expand).is_zero_matrix


def test_central_inertia_is_the_parallel_axis_transfer() -> None:
    """sympy's central inertia is ``I_O - m (|r_c|^2 E - r_c r_c^T)`` with ``r_c = S / m``."""
    r_c = S_VEC / m
    expected = I_O - m * ((r_c.T * r_c)[0, 0] * sp.eye(3) - r_c * r_c.T)
    assert (central_inertia() - expected).applyfunc(sp.simplify).is_zero_matrix


# --------------------------------------------------------------------------------------------- (6.3), (6.5)


def test_kane_forcing_equals_wrench_minus_k_m_nu() -> None:
    """Kane's forcing is ``Q - K M nu`` of (6.3) with ``K`` of (6.5) and ``Q`` of (6.8)."""
    expected = WRENCH - expected_k_matrix() * expected_mass_matrix() * NU
    diff = mechanics().forcing - expected
    assert all(is_zero_polynomial(e) for e in diff)


def test_gyroscopic_terms_do_no_work() -> None:
    """``nu . (f - Q) = 0``: the velocity-dependent terms of Kane's forcing are powerless."""
    power = (NU.T * (mechanics().forcing - WRENCH))[0, 0]
    assert is_zero_polynomial(power)


def test_solved_accelerations_satisfy_kane_exactly() -> None:
    """``nu_dot`` of the result solves ``M_k nu_dot = f_k`` in exact rational arithmetic at 3 points."""
    result = mechanics()
    assert result.nu_dot is not None
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(3):
        props = physical_body(rng)
        nu, wrench = random_state(rng, props[0])
        values = [sp.Rational(round(v * 1000), 1000) for v in (*props, *nu, *wrench)]
        point = dict(zip(GENS, values, strict=True))
        x = result.nu_dot.xreplace(point)
        residual = result.mass_matrix.xreplace(point) * x - result.forcing.xreplace(point)
        assert residual == sp.zeros(6, 1)


# --------------------------------------------------------------------------------------------- S = 0


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_pole_at_centre_of_mass_gives_euler_equations() -> None:
    """With ``S = 0``: ``m (Vdot + Omega x V) = F`` and ``I Omega_dot + Omega x I Omega = L`` (exact)."""
    result = mechanics()
    at_centre = {S_x: 0, S_y: 0, S_z: 0}
    v_dot, w_dot = sp.Matrix(NU_DOT[:3]), sp.Matrix(NU_DOT[3:])
    euler = sp.Matrix.vstack(
        m * (v_dot + OMEGA.cross(V_VEC)) - FORCE,
        I_O * w_dot + OMEGA.cross(I_O * OMEGA) - TORQUE,
    )
    kane = result.mass_matrix.xreplace(at_centre) * NU_DOT - result.forcing.xreplace(at_centre)
    assert (kane - euler).applyfunc(sp.expand).is_zero_matrix

    # The solved accelerations, too: translation explicitly, rotation through I Omega_dot.
    x = result.nu_dot.xreplace(at_centre)
    assert (sp.Matrix(x[:3]) - (FORCE / m - OMEGA.cross(V_VEC))).applyfunc(sp.simplify).is_zero_matrix
    rotation = I_O * sp.Matrix(x[3:]) - (TORQUE - OMEGA.cross(I_O * OMEGA))
    assert rotation.applyfunc(lambda e: sp.expand(sp.numer(sp.together(e)))).is_zero_matrix


# --------------------------------------------------------------------------------------------- vs newton_euler


@pytest.mark.slow
def test_newton_euler_nu_dot_solves_kane_symbolically() -> None:
    """``M_k nu_dot_NE = f_k`` as an identity in all 22 symbols.

    Each ``nu_dot_NE`` entry is brought to one fraction ``n_j / d_j``; with a common multiple ``D`` of the
    ``d_j`` (a nonzero polynomial), ``D (M_k nu_dot_NE - f_k)`` must be the zero polynomial.
    """
    result = mechanics()
    nums, dens = [], []
    for e in newton_euler_nu_dot():
        n, d = sp.fraction(sp.together(e))
        nums.append(sp.Poly(n, *GENS))
        dens.append(sp.Poly(d, *GENS))
    common = dens[0]
    for d in dens[1:]:
        if not common.rem(d).is_zero:
            common = common * d
    assert not common.is_zero
    factors = [common.exquo(d) for d in dens]
    zero = sp.Poly(0, *GENS)
    for i in range(6):
        lhs = sum(
            (sp.Poly(result.mass_matrix[i, j], *GENS) * nums[j] * factors[j] for j in range(6)), zero
        )
        assert (lhs - sp.Poly(result.forcing[i], *GENS) * common).is_zero


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_newton_euler_nu_dot_matches_mechanics_numerically() -> None:
    """60 random physical bodies and states: Newton–Euler, Kane (numeric solve), Kane (symbolic LU solve)."""
    newton = lambdified("newton_euler")
    kane_lu = lambdified("mechanics")
    result = mechanics()
    m_k = sp.lambdify([list(MASS)], result.mass_matrix, modules="numpy")
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(60):
        props = physical_body(rng)
        nu, wrench = random_state(rng, props[0])
        reference = mechanics_nu_dot_numeric(props, nu, wrench)
        m6 = np.asarray(m_k(props), dtype=float)
        assert np.all(np.linalg.eigvalsh(m6) > 0)  # a physical body: M symmetric positive definite
        # Tolerance: a backward-stable 6x6 solve is accurate to a few cond(M) eps; cond(M) < 100 here
        # (asserted; 38 at most with this seed) gives a few 1e-14 (7e-15 observed), so 1e-12 of the
        # largest acceleration has a margin of > 10.
        assert np.linalg.cond(m6) < 100
        scale = np.abs(reference).max()
        for candidate in (newton(props, nu, wrench), kane_lu(props, nu, wrench)):
            np.testing.assert_allclose(
                np.asarray(candidate, dtype=float).ravel(), reference, rtol=0, atol=1e-12 * scale
            )


# --------------------------------------------------------------------------------------------- API


def test_numeric_rejects_wrong_shapes() -> None:
    good_mass = physical_body(np.random.default_rng(RNG_SEED))
    with pytest.raises(ValueError, match="mass must have shape"):
        mechanics_nu_dot_numeric(good_mass[:9], np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="nu must have shape"):
        mechanics_nu_dot_numeric(good_mass, np.zeros((6, 1)), np.zeros(6))
    with pytest.raises(ValueError, match="wrench must have shape"):
        mechanics_nu_dot_numeric(good_mass, np.zeros(6), np.zeros(5))


def test_numeric_free_body_at_rest_accelerates_with_f_over_m() -> None:
    """Analytic limit: at rest, a force through the centre of mass gives ``Vdot = F / m``, ``Omega_dot = 0``."""
    props = physical_body(np.random.default_rng(RNG_SEED + 2))
    r_c = props[1:4] / props[0]
    force = np.array([3.0, -2.0, 5.0])
    torque_about_pole = np.cross(r_c, force)  # the force acts at G: its moment about O is r_c x F
    nu_dot = mechanics_nu_dot_numeric(props, np.zeros(6), np.concatenate([force, torque_about_pole]))
    # Tolerance: rounding of a well-conditioned 6x6 solve, entries O(1): 1e-12 absolute.
    np.testing.assert_allclose(nu_dot, np.concatenate([force / props[0], np.zeros(3)]), rtol=0, atol=1e-12)


@pytest.mark.slow
def test_two_body_ode_matches_kane_for_two_bodies_on_a_spring() -> None:
    """``two_body_ode`` against Kane's equations of two free bodies joined by point forces at the hook
    (:func:`derivation.crosscheck.two_body_nu_dot_numeric`): with the hook's damping and rotational stiffness
    set to zero the two are the same mechanics (the isotropic spring's potential), so they agree to 1e-9 at
    deflected, moving, rotating states with an off-centre hook and a pitched mounting."""
    from catapult.contract.schema import P
    from catapult.model import parameters
    from catapult.model.attachment import rigid_two_body_state
    from catapult.model.equilibrium import rest_equilibrium
    from catapult.runtime.functions import load
    from derivation.crosscheck import two_body_nu_dot_numeric

    config = parameters.CatapultConfig()
    p = parameters.model_vector(config)
    changes = {"uav.hook_damping_Nspm": 0.0, "uav.hook_rotational_stiffness_Nmprad": 0.0,
               "uav.hook_rotational_damping_Nmsprad": 0.0, "uav.hook_x_m": 0.08, "uav.hook_y_m": 0.02,
               "uav.cg_x_m": 0.03, "uav.cg_y_m": -0.01, "uav.mount_pitch_rad": 0.07}
    for name, value in changes.items():
        p[P.index(name)] = value
    hook = [p[P.index(f"uav.hook_{a}_m")] for a in "xyz"]
    cg = [p[P.index(f"uav.cg_{a}_m")] for a in "xyz"]
    c, b = config.cart, config.uav
    constants = {
        "m_S": c.mass_kg, "I_S_xx": c.inertia_xx_kgm2, "I_S_yy": c.inertia_yy_kgm2, "I_S_zz": c.inertia_zz_kgm2,
        # sympy's inertia() takes the tensor's components: the products of (6.4) with a minus sign.
        "I_S_xy": -c.inertia_xy_kgm2, "I_S_yz": -c.inertia_yz_kgm2, "I_S_zx": -c.inertia_xz_kgm2,
        "m_C": b.mass_kg, "I_C_xx": b.inertia_xx_kgm2, "I_C_yy": b.inertia_yy_kgm2, "I_C_zz": b.inertia_zz_kgm2,
        "I_C_xy": 0.0, "I_C_yz": 0.0, "I_C_zx": -b.inertia_xz_kgm2,
        "hook_x": hook[0], "hook_y": hook[1], "hook_z": hook[2], "cg_x": cg[0], "cg_y": cg[1], "cg_z": cg[2],
        "mount_pitch": p[P.index("uav.mount_pitch_rad")], "k_t": p[P.index("uav.hook_stiffness_Npm")],
    }
    ode, outputs = load("two_body_ode"), load("two_body_outputs")
    names = [outputs.name_out(i) for i in range(outputs.n_out())]
    rng = np.random.default_rng(RNG_SEED)
    x = rest_equilibrium(config).state.copy()
    u = np.array([88.0, 8.0])
    for _ in range(4):
        x[6:12] = rng.normal(scale=[10.0, 0.3, 0.3, 0.5, 0.5, 0.5])
        x2 = rigid_two_body_state(x, p) + rng.normal(scale=1e-3, size=24) * np.r_[np.ones(6), 1e3 * np.ones(6),
                                                                                   np.ones(6), 1e3 * np.ones(6)]
        out = dict(zip(names, (np.asarray(v, dtype=float).ravel() for v in outputs(x2, u, p)), strict=True))
        for body, wrench in (("cart", out["cart_applied"]), ("uav", out["uav_applied"])):
            constants.update(zip([f"{n}_{body}" for n in ("X", "Y", "Z", "L", "M", "N")], wrench, strict=True))
        xdot = np.asarray(ode(x2, u, p), dtype=float).ravel()
        expected = two_body_nu_dot_numeric(x2, constants)
        got = np.concatenate([xdot[6:12], xdot[18:24]])
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
