"""Tests of :mod:`catapult.model.mass_properties`: exact round trips, parallel-axis theorem, additivity, validation.

Reference values are independent of the code under test: rotations built from random quaternions,
principal moments drawn to satisfy (or violate) the triangle inequalities, and clouds of point masses whose
moments and products of inertia are summed component by component with the sign convention of (6.4).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catapult.model.mass_properties import MassProperties, check_mass_properties, inertia_from_vector

# Rounding tolerance of the parallel-axis theorem relative to the largest entry of the *pole* inertia: the
# Steiner term m |r|^2 is added and subtracted, so only ~1e-16 of that scale survives; 1e-12 leaves margin.
RTOL = 1e-12

finite = {"allow_nan": False, "allow_infinity": False}


@st.composite
def rotations(draw: st.DrawFn) -> np.ndarray:
    """Proper rotation matrices from normalised random quaternions."""
    q = np.array(draw(st.lists(st.floats(-1.0, 1.0, **finite), min_size=4, max_size=4)))
    n = float(np.linalg.norm(q))
    if n < 1e-3:
        q, n = np.array([1.0, 0.0, 0.0, 0.0]), 1.0
    w, x, y, z = q / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@st.composite
def principal_moments(draw: st.DrawFn) -> np.ndarray:
    """Three positive moments satisfying the triangle inequalities (the plate limit I_3 = I_1 + I_2 included)."""
    a = draw(st.floats(0.01, 10.0, **finite))
    b = draw(st.floats(0.01, 10.0, **finite))
    u = draw(st.floats(0.01, 1.0, **finite))
    c = abs(a - b) + u * (a + b - abs(a - b))
    return np.array([a, b, c])


@st.composite
def bodies(draw: st.DrawFn) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre of mass, central inertia) of a random physical body."""
    mass = draw(st.floats(0.1, 10.0, **finite))
    com = np.array(draw(st.lists(st.floats(-2.0, 2.0, **finite), min_size=3, max_size=3)))
    r = draw(rotations())
    central = r @ np.diag(draw(principal_moments())) @ r.T
    return mass, com, central


def _scale(mp: MassProperties) -> float:
    return float(np.max(np.abs(mp.inertia)))


@settings(max_examples=200, deadline=None)
@given(bodies())
def test_vector_round_trip_is_exact(body: tuple[float, np.ndarray, np.ndarray]) -> None:
    mp = MassProperties.from_centroidal(*body)
    v = mp.to_vector()
    assert v.shape == (10,)
    back = MassProperties.from_vector(v)
    assert np.array_equal(back.to_vector(), v)
    assert back == mp
    assert np.array_equal(back.inertia, back.inertia.T)


@settings(max_examples=200, deadline=None)
@given(bodies())
def test_parallel_axis_round_trip(body: tuple[float, np.ndarray, np.ndarray]) -> None:
    mass, com, central = body
    mp = MassProperties.from_centroidal(mass, com, central)
    tol = RTOL * _scale(mp)
    assert mp.mass == mass
    np.testing.assert_allclose(mp.centre_of_mass, com, rtol=0, atol=1e-15 * (1 + np.max(np.abs(com))))
    np.testing.assert_allclose(mp.central_inertia, 0.5 * (central + central.T), rtol=0, atol=tol)
    # Shifting to the centre of mass leaves no static moment and the central inertia.
    at_g = mp.shifted(mp.centre_of_mass)
    np.testing.assert_allclose(at_g.static_moment, 0.0, atol=1e-12 * mass * (1 + np.max(np.abs(com))))
    np.testing.assert_allclose(at_g.inertia, mp.central_inertia, rtol=0, atol=tol)


@settings(max_examples=200, deadline=None)
@given(bodies(), st.lists(st.floats(-2.0, 2.0, **finite), min_size=3, max_size=3))
def test_shift_there_and_back(body: tuple[float, np.ndarray, np.ndarray], pole: list[float]) -> None:
    mp = MassProperties.from_centroidal(*body)
    p = np.array(pole)
    moved = mp.shifted(p)
    np.testing.assert_allclose(moved.static_moment, mp.mass * (mp.centre_of_mass - p), rtol=1e-12, atol=1e-12)
    back = moved.shifted(-p)
    assert back.isclose(mp, rtol=RTOL * max(1.0, _scale(moved) / _scale(mp)))


@pytest.mark.slow  # 0.5-2 s: default suite budget
@settings(max_examples=200, deadline=None)
@given(bodies(), rotations())
def test_rotation_is_a_change_of_axes(body: tuple[float, np.ndarray, np.ndarray], r: np.ndarray) -> None:
    mp = MassProperties.from_centroidal(*body)
    rot = mp.rotated(r)
    tol = RTOL * _scale(mp)
    # Invariants of a change of axes: mass, |S|, trace and principal moments of the central inertia.
    assert rot.mass == mp.mass
    np.testing.assert_allclose(np.linalg.norm(rot.static_moment), np.linalg.norm(mp.static_moment), rtol=1e-12)
    np.testing.assert_allclose(
        np.linalg.eigvalsh(rot.central_inertia), np.linalg.eigvalsh(mp.central_inertia), rtol=0, atol=10 * tol
    )
    np.testing.assert_allclose(rot.rotated(r.T).to_vector(), mp.to_vector(), rtol=0, atol=10 * tol)


def _point_cloud_vector(masses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """10-vector of point masses, summed component by component: I_x = sum m (y^2 + z^2), I_xy = sum m x y."""
    x, y, z = points.T
    return np.array(
        [
            masses.sum(),
            (masses * x).sum(),
            (masses * y).sum(),
            (masses * z).sum(),
            (masses * (y * y + z * z)).sum(),
            (masses * (x * x + z * z)).sum(),
            (masses * (x * x + y * y)).sum(),
            (masses * x * y).sum(),
            (masses * x * z).sum(),
            (masses * y * z).sum(),
        ]
    )


_TETRAHEDRON = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])


@st.composite
def clouds(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    """Four to eight point masses around a perturbed tetrahedron (never coplanar), randomly placed."""
    n = draw(st.integers(4, 8))
    masses = np.array(draw(st.lists(st.floats(0.1, 5.0, **finite), min_size=n, max_size=n)))
    size = draw(st.floats(0.05, 1.0, **finite))
    jitter = np.array(draw(st.lists(st.floats(-0.3, 0.3, **finite), min_size=3 * n, max_size=3 * n))).reshape(n, 3)
    base = np.vstack([_TETRAHEDRON, _TETRAHEDRON[: n - 4] * 0.5])
    offset = np.array(draw(st.lists(st.floats(-1.0, 1.0, **finite), min_size=3, max_size=3)))
    return masses, size * (base + jitter) + offset


@pytest.mark.slow  # a property test over many point clouds
@settings(max_examples=200, deadline=None)
@given(clouds(), clouds())
def test_addition_matches_point_mass_sum(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> None:
    body_a = MassProperties.from_vector(_point_cloud_vector(*a))
    body_b = MassProperties.from_vector(_point_cloud_vector(*b))
    union = _point_cloud_vector(np.concatenate([a[0], b[0]]), np.vstack([a[1], b[1]]))
    total = body_a + body_b
    # Sums of the same terms in a different order: agreement to rounding (1e-12 of the largest entry).
    np.testing.assert_allclose(total.to_vector(), union, rtol=0, atol=RTOL * np.max(np.abs(union)))


def test_point_cloud_sign_convention_matches_tensor() -> None:
    # Independent check of (6.4): the tensor from the 10-vector equals sum m (|r|^2 E - r r^T).
    masses = np.array([1.0, 2.0, 0.5, 1.5])
    points = np.array([[0.1, 0.2, -0.3], [-0.2, 0.1, 0.4], [0.3, -0.1, 0.2], [0.0, 0.3, -0.1]])
    direct = sum(m * (float(r @ r) * np.eye(3) - np.outer(r, r)) for m, r in zip(masses, points, strict=True))
    mp = MassProperties.from_vector(_point_cloud_vector(masses, points))
    np.testing.assert_allclose(mp.inertia, direct, rtol=1e-14, atol=1e-15)
    assert mp.inertia[0, 1] == -mp.to_vector()[7]


def test_tensor_layout_of_vector() -> None:
    mp = MassProperties.from_vector([2.0, 0.0, 0.0, 0.0, 3.0, 4.0, 5.0, 0.1, 0.2, 0.3])
    expected = np.array([[3.0, -0.1, -0.2], [-0.1, 4.0, -0.3], [-0.2, -0.3, 5.0]])
    assert np.array_equal(mp.inertia, expected)
    assert np.array_equal(inertia_from_vector(3.0, 4.0, 5.0, 0.1, 0.2, 0.3), expected)


# -- rejection -------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("mass", [-2.0, 0.0, float("nan"), float("inf")])
def test_rejects_bad_mass_naming_the_value(mass: float) -> None:
    with pytest.raises(ValueError, match=re.escape(f"uav mass = {mass!r} kg: expected a positive finite mass")):
        check_mass_properties(mass, np.zeros(3), np.eye(3), name="uav")
    with pytest.raises(ValueError, match="body mass"):
        MassProperties(mass, np.zeros(3), np.eye(3))


def test_rejects_triangle_violation_naming_the_moments() -> None:
    with pytest.raises(
        ValueError,
        match=re.escape("cart central inertia principal moments (0.1, 0.1, 0.5) kg m^2 violate the triangle"),
    ):
        check_mass_properties(4.0, np.zeros(3), np.diag([0.1, 0.5, 0.1]), name="cart")
    with pytest.raises(ValueError, match="I_3 <= I_1 \\+ I_2"):
        MassProperties.from_vector([4.0, 0, 0, 0, 0.1, 0.1, 0.5, 0, 0, 0])


@settings(max_examples=100, deadline=None)
@given(
    st.floats(0.01, 10.0, **finite),
    st.floats(0.01, 10.0, **finite),
    st.floats(1e-6, 1.0, **finite),
    rotations(),
    st.lists(st.floats(-2.0, 2.0, **finite), min_size=3, max_size=3),
)
def test_rejects_any_triangle_violation(a: float, b: float, excess: float, r: np.ndarray, com: list[float]) -> None:
    c = (a + b) * (1.0 + excess)  # violates I_3 <= I_1 + I_2 by a relative 1e-6 at least (>> 1e-12)
    central = r @ np.diag([a, b, c]) @ r.T
    with pytest.raises(ValueError, match="triangle inequality"):
        MassProperties.from_centroidal(1.0, np.array(com), central)


def test_rejects_central_inertia_that_is_not_positive_definite() -> None:
    # Positive definite about the pole but not about the centre of mass: diag(0.1, 0.5, 0.5) - 1 kg (1 m)^2.
    with pytest.raises(ValueError, match=re.escape("(-0.5, -0.5, 0.1) kg m^2 are not all positive")):
        MassProperties(1.0, np.array([1.0, 0.0, 0.0]), np.diag([0.1, 0.5, 0.5]))
    with pytest.raises(ValueError, match="not all positive"):
        check_mass_properties(1.0, np.zeros(3), np.diag([0.1, 0.1, -0.01]), name="uav")


def test_rejects_asymmetric_and_malformed_inertia() -> None:
    bad = np.diag([1.0, 1.0, 1.0])
    bad[0, 1] = 0.1
    with pytest.raises(ValueError, match=r"uav inertia .* is not symmetric"):
        check_mass_properties(1.0, np.zeros(3), bad, name="uav")
    with pytest.raises(ValueError, match="shape"):
        check_mass_properties(1.0, np.zeros(3), np.eye(2))
    with pytest.raises(ValueError, match="finite"):
        check_mass_properties(1.0, np.array([0.0, np.nan, 0.0]), np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        MassProperties.from_vector(np.ones(9))


def test_rotation_must_be_proper() -> None:
    mp = MassProperties.from_centroidal(1.0, np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match="proper orthogonal"):
        mp.rotated(np.diag([1.0, 1.0, -1.0]))


def test_value_semantics() -> None:
    mp = MassProperties.from_centroidal(2.0, np.array([0.1, 0.0, -0.2]), np.diag([0.1, 0.2, 0.25]))
    assert mp == MassProperties.from_vector(mp.to_vector())
    assert mp != mp.shifted(np.array([0.0, 0.0, 0.1]))
    with pytest.raises(ValueError, match="read-only"):
        mp.inertia[0, 0] = 5.0
    with pytest.raises(TypeError):
        hash(mp)
    with pytest.raises(TypeError):
        _ = mp + 1.0
