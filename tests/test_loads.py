"""Tests of :mod:`derivation.loads` (paper section 7): every wrench against an independent computation.

The SymPy expressions are evaluated numerically with ``sympy.lambdify`` at chosen states and parameter
vectors; the expected values are computed here from first principles with NumPy: rotations from
``scipy.spatial.transform.Rotation`` (the direction-cosine matrices of (5.5) are the transposes of its
intrinsic ``"ZYX"`` active rotations), mass properties from :class:`catapult.model.mass_properties.MassProperties`,
the levitation law from its NumPy mirror :mod:`catapult.model.levitation_fit`, and Newton's and Euler's laws
written out for the attached UAV.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from functools import cache

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

import catapult.model.levitation_fit as lf
from catapult.model.mass_properties import MassProperties, inertia_from_vector
from catapult.model.parameters import P_NAMES, CatapultConfig, model_vector, p_index, with_values
from derivation import loads, model
from derivation.symbols import NU_DOT, STATE

P_SYMBOLS = [loads.param(n) for n in P_NAMES]
#: Every symbol a load may depend on: state, inputs, the accelerations of the attachment wrench, p.
ARGUMENTS = [*STATE, model.F_MOTOR, model.T_UAV, *NU_DOT, *P_SYMBOLS]
IX = {str(s): i for i, s in enumerate(STATE)}
#: Index of (x, y) signs of loads.CONTAINERS: front-left, front-right, rear-left, rear-right.
FRONT, REAR, LEFT, RIGHT = (0, 1), (2, 3), (0, 2), (1, 3)


# ---------------------------------------------------------------------------------------------- helpers
def evaluate(expr: sp.Matrix, x: Sequence[float], p: np.ndarray, u: Sequence[float] = (0.0, 0.0),
             nu_dot: Sequence[float] = (0.0,) * 6) -> np.ndarray:
    """Numeric value of a SymPy matrix of the loads.

    Parameters
    ----------
    expr : sympy.Matrix
        Expression in the state, ``F_motor``, ``T_uav``, ``NU_DOT``, the parameters and the m/f angles
        (replaced by their parameters ``track.base_*_rad``).
    x : sequence of float, length 12
        State.
    p : numpy.ndarray
        Parameter vector in :data:`catapult.model.parameters.P_NAMES` order.
    u : sequence of float, length 2
        ``[F_motor, T_uav]`` [N].
    nu_dot : sequence of float, length 6
        Body accelerations used by the attachment wrench.

    Returns
    -------
    numpy.ndarray
        The entries of ``expr``, flattened.
    """
    return np.array(_compiled(sp.ImmutableMatrix(expr))(*x, *u, *nu_dot, *p), dtype=float)


@cache
def _compiled(expr: sp.ImmutableMatrix) -> Callable[..., list[float]]:
    """NumPy function of :data:`ARGUMENTS` for ``expr`` (cached per expression)."""
    # cse=True: common subexpressions once, which keeps the printing of the larger wrenches fast.
    return sp.lambdify(ARGUMENTS, list(expr.xreplace(model.base_angles())), modules="numpy", cse=True)


def state(**values: float) -> np.ndarray:
    """A 12-state with the named entries set (``z_f``, ``theta``, ``U``, ...) and the others zero."""
    x = np.zeros(12)
    for name, value in values.items():
        x[IX[name]] = value
    return x


def params(values: Mapping[str, float] | None = None) -> np.ndarray:
    """``p`` of the default configuration with ``values`` (``{"group.key": value}``) replaced."""
    config = CatapultConfig() if values is None else with_values(CatapultConfig(), values)
    return model_vector(config)


def pv(p: np.ndarray, name: str) -> float:
    """The value of parameter ``name`` in ``p``."""
    return float(p[p_index(name)])


def dcm(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Direction-cosine matrix of (5.5) (yaw, then pitch, then roll) built with SciPy.

    ``Rotation.from_euler("ZYX", [yaw, pitch, roll])`` is the active rotation taking the old axes onto the
    new ones; the DCM (old components to new components) is its transpose.
    """
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix().T


def r_s_m(x: np.ndarray) -> np.ndarray:
    """``R_s/m`` of the state ``x``."""
    return dcm(x[3], x[4], x[5])


def r_m_f(p: np.ndarray) -> np.ndarray:
    """``R_m/f``: bank and inclination of the base, zero yaw."""
    return dcm(pv(p, "track.base_bank_rad"), pv(p, "track.base_inclination_rad"), 0.0)


def r_c_s(p: np.ndarray) -> np.ndarray:
    """``R_c/s``: the UAV axes pitched nose-up by the mount pitch."""
    return dcm(0.0, pv(p, "uav.mount_pitch_rad"), 0.0)


def vec(p: np.ndarray, prefix: str) -> np.ndarray:
    """``[prefix_x_m, prefix_y_m, prefix_z_m]`` of ``p`` (``"uav.cg"``, ``"uav.hook"``)."""
    return np.array([pv(p, f"{prefix}_{axis}_m") for axis in "xyz"])


def uav_central_inertia_c(p: np.ndarray) -> np.ndarray:
    """UAV inertia about its centre of mass in its axes c (I_xy = I_yz = 0)."""
    return inertia_from_vector(pv(p, "uav.inertia_xx_kgm2"), pv(p, "uav.inertia_yy_kgm2"),
                               pv(p, "uav.inertia_zz_kgm2"), 0.0, pv(p, "uav.inertia_xz_kgm2"), 0.0)


def container_point(p: np.ndarray, i: int) -> np.ndarray:
    """Body coordinates of the measuring point of container ``i`` (front +x, right +y, underside +z)."""
    sx, sy = loads.CONTAINERS[i]
    return np.array([sx * pv(p, "cart.container_x_m"), sy * pv(p, "cart.container_y_m"),
                     pv(p, "cart.container_z_m")])


def geometric_gaps(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gaps above the rail plane z_m = 0 and lateral offsets from the rail centre lines [m].

    The container point is rotated into m with the active rotation (the transpose of ``R_s/m``) and added
    to the pole's position in m.
    """
    pole_m = r_m_f(p) @ x[0:3]
    gaps, offsets = np.zeros(4), np.zeros(4)
    for i in range(4):
        point_m = pole_m + r_s_m(x).T @ container_point(p, i)
        gaps[i] = -point_m[2]
        offsets[i] = point_m[1] - loads.CONTAINERS[i][1] * pv(p, "track.rail_half_spacing_m")
    return gaps, offsets


def container_coefficient(p: np.ndarray) -> float:
    """``A_c`` [N] of one container from the NumPy mirror of the law."""
    scale = lf.container_force_scale(
        pv(p, "levitation.discs_per_container"), pv(p, "levitation.disc_diameter_m"),
        pv(p, "levitation.disc_thickness_m"), pv(p, "levitation.reference_disc_diameter_m"),
        pv(p, "levitation.reference_disc_thickness_m"), pv(p, "levitation.field_factor"))
    return scale * pv(p, "levitation.reference_force_N")


#: Parameter sets that switch on what the defaults leave at zero (offsets, products of inertia, base angles).
OFFSET_CASES: list[dict[str, float]] = [
    {},
    {"uav.cg_x_m": 0.05, "uav.cg_y_m": -0.01, "uav.cg_z_m": -0.12, "uav.mount_pitch_rad": 0.2,
     "uav.inertia_xz_kgm2": -0.01, "cart.inertia_xy_kgm2": 0.002, "cart.inertia_xz_kgm2": -0.003,
     "cart.inertia_yz_kgm2": 0.001, "track.base_inclination_rad": 0.1, "track.base_bank_rad": -0.03},
    {"uav.cg_x_m": -0.08, "uav.cg_y_m": 0.02, "uav.mount_pitch_rad": -0.1, "uav.hook_x_m": 0.03,
     "track.base_inclination_rad": -0.05, "track.base_bank_rad": 0.02},
]


# ------------------------------------------------------------------------------------------------ mass
@pytest.mark.parametrize("case", OFFSET_CASES, ids=["default", "offset_pitched", "offset_other"])
def test_combined_mass_equals_numeric_sum(case: dict[str, float]) -> None:
    p = params(case)
    got = evaluate(loads.combined_mass(), state(), p)
    cart = MassProperties.from_centroidal(
        pv(p, "cart.mass_kg"), np.zeros(3),
        inertia_from_vector(*(pv(p, f"cart.inertia_{k}_kgm2") for k in ("xx", "yy", "zz", "xy", "xz", "yz"))))
    # UAV: central inertia in c, expressed in s (R_new/old = R_s/c = R_c/s^T), then moved from its CG to
    # the cart's pole: shifted() takes the new pole seen from the old one, the cart's CoM at -r_B.
    uav_c = MassProperties.from_centroidal(pv(p, "uav.mass_kg"), np.zeros(3), uav_central_inertia_c(p))
    uav_pole = uav_c.rotated(r_c_s(p).T).shifted(-vec(p, "uav.cg"))
    expected = (cart + uav_pole).to_vector()
    # 1e-12 relative: the same sums and products in double precision, in another order.
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.max(np.abs(expected)))


def test_uav_mass_about_own_cg_is_central() -> None:
    p = params(OFFSET_CASES[1])
    got = evaluate(loads.uav_mass_about_own_cg(), state(), p)
    expected = MassProperties.from_centroidal(pv(p, "uav.mass_kg"), np.zeros(3), uav_central_inertia_c(p))
    np.testing.assert_array_equal(got, expected.to_vector())  # exact: a copy of the parameters


# --------------------------------------------------------------------------------------------- gravity
@pytest.mark.parametrize("case", OFFSET_CASES, ids=["default", "offset_pitched", "offset_other"])
def test_gravity_wrench_is_weight_rotated_into_s(case: dict[str, float]) -> None:
    p = params(case)
    x = state(z_f=-0.04, phi=0.03, theta=-0.02, psi=0.05)
    got = evaluate(loads.gravity_wrench(loads.combined_mass()), x, p)
    m = pv(p, "cart.mass_kg") + pv(p, "uav.mass_kg")
    r_c = pv(p, "uav.mass_kg") * vec(p, "uav.cg") / m  # the cart's CoM is the pole
    force = m * (r_s_m(x) @ r_m_f(p) @ np.array([0.0, 0.0, pv(p, "environment.gravity_mps2")]))
    np.testing.assert_allclose(got[:3], force, rtol=0, atol=1e-12 * m * 9.81)
    np.testing.assert_allclose(got[3:], np.cross(r_c, force), rtol=0, atol=1e-12 * m * 9.81)
    # A rotation keeps the magnitude: |F| = m g (to rounding).
    assert np.linalg.norm(got[:3]) == pytest.approx(m * pv(p, "environment.gravity_mps2"), rel=1e-14)


# ----------------------------------------------------------------------------------------- levitation
def _model_gaps(x: np.ndarray, p: np.ndarray, key: str = "gap") -> np.ndarray:
    """``key`` (``"gap"``, ``"offset"``, ``"gap_rate"``, ...) of :func:`loads.container_kinematics`, 4 containers."""
    return np.array([evaluate(sp.Matrix([loads.container_kinematics(i)[key]]), x, p)[0] for i in range(4)])


@pytest.mark.parametrize("case", [OFFSET_CASES[0], OFFSET_CASES[1]], ids=["level_base", "tilted_base"])
@pytest.mark.parametrize("angles", [(0.0, 0.02, 0.0), (0.015, 0.0, 0.0), (0.01, -0.02, 0.04)],
                         ids=["pitch", "roll", "all"])
def test_gaps_equal_geometric_gaps(case: dict[str, float], angles: tuple[float, float, float]) -> None:
    p = params(case)
    x = state(x_f=1.5, y_f=0.004, z_f=-0.041, phi=angles[0], theta=angles[1], psi=angles[2])
    gaps, offsets = geometric_gaps(x, p)
    # 1e-12 m: the same rotation in another factorisation (SciPy's quaternions), rounding only.
    np.testing.assert_allclose(_model_gaps(x, p), gaps, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_model_gaps(x, p, "offset"), offsets, rtol=0, atol=1e-12)


def test_level_gap_is_height_minus_container_depth() -> None:
    p = params()
    z = -0.041
    gaps = _model_gaps(state(z_f=z), p)
    # Exact geometry of a level cart: the undersides are container_z_m below the pole at height -z.
    np.testing.assert_allclose(gaps, -z - pv(p, "cart.container_z_m"), rtol=0, atol=1e-15)


def test_pitch_and_roll_move_opposite_gaps() -> None:
    p = params()
    level = _model_gaps(state(z_f=-0.04), p)
    pitched = _model_gaps(state(z_f=-0.04, theta=0.02), p) - level
    rolled = _model_gaps(state(z_f=-0.04, phi=0.02), p) - level
    cx, cy, cz = (pv(p, f"cart.container_{k}_m") for k in "xyz")
    # Nose up (theta > 0, z down): the front containers rise, the rear ones sink. Exact plane geometry of
    # the point (+-cx, cz) turned by theta: the gap changes by +-cx sin(theta) + cz (1 - cos(theta)).
    assert np.all(pitched[list(FRONT)] > 0) and np.all(pitched[list(REAR)] < 0)
    np.testing.assert_allclose(pitched[list(FRONT)] - pitched[list(REAR)], 2 * cx * np.sin(0.02), rtol=1e-12)
    np.testing.assert_allclose(pitched[list(FRONT)] + pitched[list(REAR)], 2 * cz * (1 - np.cos(0.02)), rtol=1e-9)
    # Roll right (phi > 0): the right (+y) containers sink, the left ones rise, by -+cy sin(phi) + cz (1 - cos).
    assert np.all(rolled[list(RIGHT)] < 0) and np.all(rolled[list(LEFT)] > 0)
    np.testing.assert_allclose(rolled[list(LEFT)] - rolled[list(RIGHT)], 2 * cy * np.sin(0.02), rtol=1e-12)
    np.testing.assert_allclose(rolled[list(LEFT)] + rolled[list(RIGHT)], 2 * cz * (1 - np.cos(0.02)), rtol=1e-9)


@pytest.mark.slow  # lambdified SymPy over the 16 discs (3 s level, 1.3 s tilted); tests/test_levitation.py: the law
@pytest.mark.parametrize("angles", [(0.0, 0.0, 0.0), (0.01, -0.02, 0.03)], ids=["level", "tilted"])
def test_levitation_force_equals_numeric_law(angles: tuple[float, float, float]) -> None:
    p = params(OFFSET_CASES[1])
    x = state(y_f=0.003, z_f=-0.04, phi=angles[0], theta=angles[1], psi=angles[2])
    gaps, offsets = geometric_gaps(x, p)
    a_c = container_coefficient(p)
    lam, h_fc = pv(p, "levitation.decay_length_m"), pv(p, "levitation.field_cooling_height_m")
    for i in range(4):
        wrench = evaluate(loads.levitation_wrench(i), x, p)
        force_m = r_s_m(x).T @ wrench[:3]
        c_lat = pv(p, "levitation.lateral_coefficient")
        expected_up = lf.vertical_force(gaps[i], a_c, lam, h_fc, offsets[i], c_lat)
        expected_y = lf.lateral_force(gaps[i], offsets[i], a_c, lam, h_fc, c_lat)
        # 1e-12 N: F ~ 10 N evaluated by two implementations of the same exponentials.
        assert force_m[0] == pytest.approx(0.0, abs=1e-12)
        assert -force_m[2] == pytest.approx(float(expected_up), abs=1e-12)
        assert force_m[1] == pytest.approx(float(expected_y), abs=1e-12)
        assert expected_up > 0  # repulsive below the cooling height: the container is pushed up
        # A concentrated force at the container's point: torque about the pole r_i x F.
        np.testing.assert_allclose(wrench[3:], np.cross(container_point(p, i), wrench[:3]), rtol=0, atol=1e-12)


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_levitation_damping_opposes_the_motion() -> None:
    p = params()
    w, v = 0.2, -0.1  # sinking and moving left
    x = state(z_f=-0.04, V=v, W=w)
    rest = state(z_f=-0.04)
    # Level cart: the gap closes at W, the offset changes at V (exact kinematics of a translating body).
    np.testing.assert_allclose(_model_gaps(x, p, "gap_rate"), -w, rtol=0, atol=1e-15)
    np.testing.assert_allclose(_model_gaps(x, p, "offset_rate"), v, rtol=0, atol=1e-15)
    c_z, c_y = pv(p, "levitation.vertical_damping_Nspm"), pv(p, "levitation.lateral_damping_Nspm")
    for i in range(4):
        extra = evaluate(loads.levitation_wrench(i), x, p)[:3] - evaluate(loads.levitation_wrench(i), rest, p)[:3]
        # Linear dampers: -c times the velocity of the point, so they oppose it.
        np.testing.assert_allclose(extra, [0.0, -c_y * v, -c_z * w], rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------------------------- motor
@pytest.mark.parametrize("motor_x", [0.0, 0.07])
def test_motor_thrust_below_com_pitches_nose_up(motor_x: float) -> None:
    p = params({"cart.motor_x_m": motor_x})
    thrust = 120.0
    got = evaluate(loads.motor_wrench(model.F_MOTOR), state(), p, u=(thrust, 0.0))
    mz = pv(p, "cart.motor_z_m")
    # [mx, 0, mz] x [F, 0, 0] = [0, F mz, 0]; positive M is nose up (about +y with z down: x turns to -z).
    np.testing.assert_allclose(got, [thrust, 0, 0, 0, thrust * mz, 0], rtol=1e-15, atol=0)
    assert mz > 0 and got[4] > 0


def test_motor_thrust_is_along_the_rails() -> None:
    p = params({"cart.motor_x_m": 0.05})
    x = state(phi=0.02, theta=-0.03, psi=0.04)
    thrust = 80.0
    got = evaluate(loads.motor_wrench(model.F_MOTOR), x, p, u=(thrust, 0.0))
    force = r_s_m(x) @ np.array([thrust, 0.0, 0.0])
    point = np.array([pv(p, "cart.motor_x_m"), 0.0, pv(p, "cart.motor_z_m")])
    np.testing.assert_allclose(got[:3], force, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[3:], np.cross(point, force), rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------------------------ drag
def test_cart_drag_opposes_velocity() -> None:
    p = params()
    rng = np.random.default_rng(7)
    k = 0.5 * pv(p, "environment.air_density_kgpm3") * pv(p, "cart.drag_area_m2")
    eps = pv(p, "uav.airspeed_regularisation_mps")
    for _ in range(5):
        velocity = rng.uniform(-25, 25, 3)
        got = evaluate(loads.cart_drag_wrench(), state(U=velocity[0], V=velocity[1], W=velocity[2]), p)
        speed = np.linalg.norm(velocity)
        assert got[:3] @ velocity < 0
        np.testing.assert_allclose(np.cross(got[:3], velocity), 0.0, atol=1e-12 * speed**3)
        # |F| = 1/2 rho C_D A |V| sqrt(|V|^2 + eps^2): quadratic drag with the documented regularisation.
        assert np.linalg.norm(got[:3]) == pytest.approx(k * speed * np.hypot(speed, eps), rel=1e-13)
        np.testing.assert_array_equal(got[3:], 0.0)


# ----------------------------------------------------------------------------------------- UAV aero
@cache
def _aero_function() -> Callable[..., list[float]]:
    """NumPy function ``(u, v, w, q, *p) -> [X, Y, Z, L, M, N]`` of :func:`loads.uav_aero_forces`."""
    u_, v_, w_, q_ = sp.symbols("u_ v_ w_ q_", real=True)
    aero = loads.uav_aero_forces(sp.Matrix([u_, v_, w_]), q_)
    return sp.lambdify([u_, v_, w_, q_, *P_SYMBOLS], [*aero.force_c, *aero.moment_c], modules="numpy")


def _aero(v_c: Sequence[float], q: float, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """UAV aerodynamic force and moment (axes c) at airspeed ``v_c`` [m/s] and pitch rate ``q`` [rad/s]."""
    out = np.array(_aero_function()(*v_c, q, *p), dtype=float)
    return out[:3], out[3:]


def test_uav_aero_vanishes_at_rest_with_the_regularisation() -> None:
    p = params()
    weight = pv(p, "uav.mass_kg") * pv(p, "environment.gravity_mps2")
    force, moment = _aero((0.0, 0.0, 0.0), 0.0, p)
    # At rest only the regularisation speed eps = 0.5 m/s remains: a few grams-force.
    assert np.linalg.norm(force) < 1e-2 * weight
    assert np.linalg.norm(moment) < 1e-2 * weight * pv(p, "uav.mean_chord_m")
    # and it vanishes as eps^2 (dynamic pressure 1/2 rho eps^2; alpha = atan2(0, eps) = 0 for any eps).
    small = params({"uav.airspeed_regularisation_mps": 1e-3})
    force_small, _ = _aero((0.0, 0.0, 0.0), 0.0, small)
    ratio = (1e-3 / pv(p, "uav.airspeed_regularisation_mps")) ** 2
    np.testing.assert_allclose(force_small, force * ratio, rtol=1e-12)


def test_uav_lift_grows_with_alpha_and_drag_opposes_airspeed() -> None:
    p = params()
    speed = 25.0
    alphas = np.linspace(-0.1, 0.2, 7)
    lifts, moments = [], []
    for alpha in alphas:
        v_c = speed * np.array([np.cos(alpha), 0.0, np.sin(alpha)])
        force, moment = _aero(v_c, 0.0, p)
        along = v_c / speed
        lift_dir = np.cross([0.0, 1.0, 0.0], along)  # normal to the airspeed, "up" (-z at alpha = 0)
        assert force @ along < 0  # drag opposes the airspeed
        assert force[1] == 0.0
        lifts.append(force @ lift_dir)
        moments.append(moment[1])
    lifts = np.array(lifts)
    assert np.all(np.diff(lifts) > 0)
    assert np.all(np.diff(moments) < 0)  # cm_alpha < 0: statically stable
    # Thin-aerofoil slope 1/2 rho V^2 S C_La; the regularisation changes V and alpha by (eps / V)^2 = 4e-4.
    qs = 0.5 * pv(p, "environment.air_density_kgpm3") * speed**2 * pv(p, "uav.wing_area_m2")
    slope = np.polyfit(alphas, lifts, 1)[0]
    assert slope == pytest.approx(qs * pv(p, "uav.cl_alpha_per_rad"), rel=1e-3)


# ---------------------------------------------------------------------------------------- attachment
@cache
def _attachment() -> sp.ImmutableMatrix:
    """``Q^SB`` of the UAV's weight, aerodynamics and thrust (built once: the expansion takes a second)."""
    uav_loads = loads.gravity_wrench(loads.uav_mass_about_pole()) + loads.uav_wrench(model.T_UAV)
    return sp.ImmutableMatrix(loads.attachment_wrench(uav_loads))


@pytest.mark.parametrize("angles", [(0.0, 0.0, 0.0), (0.02, -0.03, 0.1)], ids=["level", "tilted"])
def test_hook_carries_the_uav_weight_at_rest(angles: tuple[float, float, float]) -> None:
    # No air (rho = 0): no aerodynamics at all, so the hook carries exactly the weight.
    p = params({**OFFSET_CASES[1], "environment.air_density_kgpm3": 0.0})
    x = state(z_f=-0.04, phi=angles[0], theta=angles[1], psi=angles[2])
    assert np.all(evaluate(loads.uav_wrench(model.T_UAV), x, p) == 0.0)
    got = evaluate(_attachment(), x, p)
    m_b, g = pv(p, "uav.mass_kg"), pv(p, "environment.gravity_mps2")
    r_c_f = r_c_s(p) @ r_s_m(x) @ r_m_f(p)
    weight_s = r_s_m(x) @ r_m_f(p) @ np.array([0.0, 0.0, m_b * g])
    # Statics of the UAV: the hook force balances the weight, -R_c/f [0, 0, m_B g] (upward support) ...
    np.testing.assert_allclose(got[:3], -r_c_f @ [0.0, 0.0, m_b * g], rtol=0, atol=1e-9)
    assert np.linalg.norm(got[:3]) == pytest.approx(m_b * g, abs=1e-9)
    # ... and its torque about the hook balances the weight's moment about the hook.
    lever = vec(p, "uav.cg") - vec(p, "uav.hook")
    np.testing.assert_allclose(got[3:], r_c_s(p) @ -np.cross(lever, weight_s), rtol=0, atol=1e-9)


def _uav_newton_euler(x: np.ndarray, nu_dot: np.ndarray, p: np.ndarray, uav_thrust: float,
                      aero_c: np.ndarray, aero_moment_c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hook wrench on the UAV from Newton's and Euler's laws about the UAV's own centre of mass.

    Parameters
    ----------
    x : numpy.ndarray
        State of the pair (velocities of the cart's pole, body axes s).
    nu_dot : numpy.ndarray
        Body accelerations of the pair.
    p : numpy.ndarray
        Parameters.
    uav_thrust : float
        Propeller thrust along x_c [N].
    aero_c, aero_moment_c : numpy.ndarray
        Aerodynamic force and moment at the UAV's centre of mass, axes c.

    Returns
    -------
    force_c, torque_hook_c, accel_c : numpy.ndarray
        Hook force on the UAV and its torque about the hook (axes c), and the UAV's acceleration (axes c).
    """
    v, omega = x[6:9], x[9:12]
    v_dot, omega_dot = nu_dot[:3], nu_dot[3:]
    r_b, hook = vec(p, "uav.cg"), vec(p, "uav.hook")
    m_b, g = pv(p, "uav.mass_kg"), pv(p, "environment.gravity_mps2")
    rcs = r_c_s(p)
    # Acceleration of a body-fixed point in a rotating frame (transport theorem, twice).
    a_b = v_dot + np.cross(omega, v) + np.cross(omega_dot, r_b) + np.cross(omega, np.cross(omega, r_b))
    weight_s = r_s_m(x) @ r_m_f(p) @ np.array([0.0, 0.0, m_b * g])
    applied_s = weight_s + rcs.T @ (aero_c + np.array([uav_thrust, 0.0, 0.0]))
    force_s = m_b * a_b - applied_s
    # Euler about the CG: tau_hook + (hook - r_B) x F_hook + M_aero = I_B dOmega/dt + Omega x I_B Omega.
    inertia_s = rcs.T @ uav_central_inertia_c(p) @ rcs
    euler = inertia_s @ omega_dot + np.cross(omega, inertia_s @ omega)
    torque_s = euler - rcs.T @ aero_moment_c - np.cross(hook - r_b, force_s)
    return rcs @ force_s, rcs @ torque_s, rcs @ a_b


@pytest.mark.parametrize("air", [False, True], ids=["vacuum", "air"])
def test_attachment_wrench_follows_newton_euler(air: bool) -> None:
    case = dict(OFFSET_CASES[1])
    if not air:
        case["environment.air_density_kgpm3"] = 0.0
    p = params(case)
    rng = np.random.default_rng(11)
    expr = _attachment()
    accel_expr = loads.uav_acceleration_c()
    for _ in range(4):
        x = state(z_f=-0.04, phi=rng.uniform(-0.05, 0.05), theta=rng.uniform(-0.05, 0.05),
                  psi=rng.uniform(-0.1, 0.1), U=rng.uniform(0, 25), V=rng.uniform(-1, 1), W=rng.uniform(-1, 1),
                  P=rng.uniform(-2, 2), Q=rng.uniform(-2, 2), R=rng.uniform(-2, 2))
        nu_dot = rng.uniform(-30, 30, 6)
        thrust = rng.uniform(0, 12)
        got = evaluate(expr, x, p, u=(0.0, thrust), nu_dot=nu_dot)
        # Airspeed of the UAV's CG in c, computed here; the aerodynamic law itself is tested above.
        rcs = r_c_s(p)
        v_c = rcs @ (x[6:9] + np.cross(x[9:12], vec(p, "uav.cg")))
        aero_c, aero_m = _aero(v_c, float((rcs @ x[9:12])[1]), p)
        if not air:
            assert np.all(aero_c == 0.0) and np.all(aero_m == 0.0)
        force_c, torque_c, accel_c = _uav_newton_euler(x, nu_dot, p, thrust, aero_c, aero_m)
        scale = pv(p, "uav.mass_kg") * 100.0
        # 1e-10 of the ~100 m/s^2 x m_B scale: Newton-Euler about the pole (6.3) versus about the CG.
        np.testing.assert_allclose(got[:3], force_c, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(got[3:], torque_c, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(evaluate(accel_expr, x, p, nu_dot=nu_dot), accel_c, rtol=0, atol=1e-12 * 100)


def test_uav_wrench_acts_at_the_uav_cg() -> None:
    p = params(OFFSET_CASES[1])
    x = state(U=15.0, W=0.5, Q=0.3)
    thrust = 6.0
    got = evaluate(loads.uav_wrench(model.T_UAV), x, p, u=(0.0, thrust))
    rcs = r_c_s(p)
    r_b = vec(p, "uav.cg")
    v_c = rcs @ (x[6:9] + np.cross(x[9:12], r_b))
    aero_c, aero_m = _aero(v_c, float((rcs @ x[9:12])[1]), p)
    force_s = rcs.T @ (aero_c + np.array([thrust, 0.0, 0.0]))
    np.testing.assert_allclose(got[:3], force_s, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[3:], np.cross(r_b, force_s) + rcs.T @ aero_m, rtol=0, atol=1e-12)
