"""Tests of :mod:`derivation.frames`: the rotation matrices of (5.5).

Reference values:

* exact identities (orthonormality, determinant, composition of elementary rotations), proved symbolically by
  reducing polynomials in ``c_a = cos(a)``, ``s_a = sin(a)`` modulo ``s_a^2 + c_a^2 - 1`` (a Groebner basis,
  so a zero normal form is a proof of the trigonometric identity);
* the standard aerospace 3-2-1 direction-cosine matrix from ``scipy.spatial.transform.Rotation``, an
  independent implementation, to 1e-14 (a few ulps of entries bounded by 1).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation
from trig_identities import assert_identity, trig_normal_form

from derivation import frames
from derivation.symbols import phi, psi, theta

ANGLES = (phi, theta, psi, frames.PHI_MF, frames.THETA_MF)
RNG_SEED = 20261213




ROTATIONS = {
    "R_s/m": frames.rotation_s_m(),
    "R_m/f": frames.rotation_m_f(),
    "R_s/f": frames.rotation_s_f(),
}


@pytest.mark.slow  # 0.5-2 s: default suite budget
@pytest.mark.parametrize("name", list(ROTATIONS))
def test_rotation_is_orthonormal_with_unit_determinant(name: str) -> None:
    # Exact identity: R R^T = E and det R = 1 (a proper rotation).
    r = ROTATIONS[name]
    assert_identity(r * r.T - sp.eye(3))
    assert_identity(r.T * r - sp.eye(3))
    assert trig_normal_form(r.det() - 1) == 0


def test_rotation_m_f_orthonormal_by_simplify() -> None:
    # Exact identity, second method: sympy.simplify (fast enough for the two-angle R_m/f).
    r = frames.rotation_m_f()
    assert (r * r.T).applyfunc(sp.simplify) == sp.eye(3)
    assert sp.simplify(r.det()) == 1


@pytest.mark.parametrize("axis", [1, 2, 3])
def test_elementary_rotation_identities(axis: int) -> None:
    a, b = sp.symbols("a b", real=True)
    r = frames.elementary(axis, a)
    e = sp.eye(3)
    # Exact: orthonormal, det 1, fixes its own axis, R(0) = E, R(a) R(b) = R(a + b), R(a)^T = R(-a).
    assert (r * r.T).applyfunc(sp.simplify) == e
    assert sp.simplify(r.det()) == 1
    assert r * e[:, axis - 1] == e[:, axis - 1]
    assert frames.elementary(axis, 0) == e
    assert (r * frames.elementary(axis, b) - frames.elementary(axis, a + b)).applyfunc(
        lambda x: sp.simplify(sp.expand_trig(x))) == sp.zeros(3)
    assert r.T == frames.elementary(axis, -a)


def test_elementary_rotations_are_passive() -> None:
    # Exact (right-hand rule, direction cosines): a frame turned +90 deg about its z axis sees the old x axis
    # along its -y axis; pitched +90 deg about y (new x = old -z), it sees the old z axis along its -x axis;
    # rolled +90 deg about x (new y = old z), it sees the old y axis along its -z axis.
    half_pi = sp.pi / 2
    assert frames.elementary(3, half_pi) * sp.Matrix([1, 0, 0]) == sp.Matrix([0, -1, 0])
    assert frames.elementary(2, half_pi) * sp.Matrix([0, 0, 1]) == sp.Matrix([-1, 0, 0])
    assert frames.elementary(1, half_pi) * sp.Matrix([0, 1, 0]) == sp.Matrix([0, 0, -1])


def test_elementary_rejects_bad_axis() -> None:
    with pytest.raises(ValueError, match="axis = 4"):
        frames.elementary(4, phi)


def test_rotations_orthonormal_at_random_angles() -> None:
    # Numeric: |R R^T - E| and |det R - 1| at 1e-14 (rounding of entries bounded by 1) at 100 random angle sets.
    rng = np.random.default_rng(RNG_SEED)
    funcs = {name: sp.lambdify(ANGLES, r, "numpy") for name, r in ROTATIONS.items()}
    for _ in range(100):
        angles = rng.uniform(-np.pi, np.pi, size=5)
        for name, f in funcs.items():
            r = np.asarray(f(*angles), dtype=float)
            np.testing.assert_allclose(r @ r.T, np.eye(3), rtol=0, atol=1e-14, err_msg=name)
            assert abs(np.linalg.det(r) - 1) < 1e-14, name


def test_rotation_m_f_is_rotation_s_m_without_yaw() -> None:
    # Section 4: R_m/f is R_s/m with psi = 0 and the m/f angles (exact, structural identity).
    expected = frames.rotation_s_m().subs({psi: 0, phi: frames.PHI_MF, theta: frames.THETA_MF}, simultaneous=True)
    assert (frames.rotation_m_f() - expected).applyfunc(sp.simplify) == sp.zeros(3)
    assert frames.rotation_m_f().free_symbols == {frames.PHI_MF, frames.THETA_MF}


def test_rotation_s_f_composes_s_m_and_m_f() -> None:
    # Exact: (5.4) uses R_s/f = R_s/m R_m/f (ground components to cart components).
    assert frames.rotation_s_f() == frames.rotation_s_m() * frames.rotation_m_f()
    # With a level base, R_s/f is R_s/m.
    level = frames.rotation_s_f().subs({frames.PHI_MF: 0, frames.THETA_MF: 0})
    assert level == frames.rotation_s_m()


def test_rotation_s_m_matches_scipy_aerospace_dcm() -> None:
    # Independent implementation: scipy's intrinsic 'ZYX' (yaw, pitch, roll) rotation is the active matrix that
    # maps body components to m components; the direction-cosine matrix R_s/m is its transpose. 1e-14 absolute.
    rng = np.random.default_rng(RNG_SEED + 1)
    f = sp.lambdify((phi, theta, psi), frames.rotation_s_m(), "numpy")
    for _ in range(50):
        roll, yaw = rng.uniform(-np.pi, np.pi, size=2)
        pitch = rng.uniform(-np.pi / 2, np.pi / 2)
        dcm = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix().T
        np.testing.assert_allclose(np.asarray(f(roll, pitch, yaw), dtype=float), dcm, rtol=0, atol=1e-14)


def test_gravity_and_attachment_frames() -> None:
    # Section 4: frame g is parallel to f.
    assert frames.rotation_g_f() == sp.eye(3)
    # R_c/s pitches the UAV nose up: its x axis, in s components R_c/s^T e_1 = [cos a, 0, -sin a], points up
    # (negative z_s, z being down) for a positive mounting pitch a.
    a = sp.Symbol("a", positive=True)
    x_c_in_s = frames.rotation_c_s(a).T * sp.Matrix([1, 0, 0])
    assert x_c_in_s == sp.Matrix([sp.cos(a), 0, -sp.sin(a)])


def test_frames_registry_names() -> None:
    assert set(frames.FRAMES) == {"f", "m", "s", "g", "c"}
    assert all(fr.name == key and fr.description for key, fr in frames.FRAMES.items())
