"""Reference frames of the catapult (paper section 4) and the rotation matrices of (5.5).

Frames, all right-handed (the paper's "clockwise Cartesian" frames):

``f``
    Fixed to the ground; ``z_f`` down along gravity, ``x_f`` along the horizontal projection of the take-off
    path. This toolkit puts its origin on the rail surface below the cart's starting point.
``m``
    Magnetic frame: ``x_m`` along the rails, ``z_m`` down, perpendicular to the catapult base; rotated from
    ``f`` by the constant base inclination ``theta_m/f`` and bank ``phi_m/f``. The rail top surface is the
    plane ``z_m = 0`` and the rail centre lines are ``y_m = +-rail_half_spacing``.
``s``
    The cart, fixed to its frame, origin at the cart's centre of mass (the pole of the equations of motion);
    oriented relative to ``m`` by the quasi-Euler angles roll ``phi``, pitch ``theta``, yaw ``psi``.
``g``
    Gravitational frame: axes parallel to ``f``, origin at the centre of mass; gravity is ``[0, 0, m g]``.
``c``
    UAV attachment: origin at the hook, axes those of the UAV's body, fixed in ``s`` by the mounting.

Every rotation matrix here is a direction-cosine (passive) matrix: ``R_a/b`` maps the components of a
vector in frame ``b`` to its components in frame ``a``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derivation.symbols import phi, psi, theta

__all__ = [
    "FRAMES",
    "PHI_MF",
    "THETA_MF",
    "Frame",
    "elementary",
    "rotation_c_s",
    "rotation_g_f",
    "rotation_m_f",
    "rotation_s_f",
    "rotation_s_m",
]

#: Constant base inclination and bank of the magnetic frame relative to the ground [rad] (section 4).
THETA_MF, PHI_MF = sp.symbols("theta_mf phi_mf", real=True)


@dataclass(frozen=True)
class Frame:
    """A reference frame of section 4: its one-letter name and what it is attached to.

    Attributes
    ----------
    name : str
        One letter: f, m, s, g or c.
    description : str
        What it is attached to.
    """

    name: str
    description: str


FRAMES: dict[str, Frame] = {
    "f": Frame("f", "ground-fixed, z down along gravity, x along the horizontal take-off path"),
    "m": Frame("m", "magnetic, x along the rails, z down normal to the base, tilted by theta_m/f, phi_m/f"),
    "s": Frame("s", "cart-fixed, origin at the cart's centre of mass, x forward, z down"),
    "g": Frame("g", "gravitational, parallel to f, origin at the centre of mass"),
    "c": Frame("c", "UAV attachment, origin at the hook, axes of the UAV body"),
}


def elementary(axis: int, angle: sp.Expr) -> sp.Matrix:
    """Direction-cosine matrix of a frame rotated by ``angle`` about its ``axis`` (1, 2 or 3) [rad].

    These are the three building blocks of every rotation in the paper: ``R = R_1(phi) R_2(theta) R_3(psi)``.

    Parameters
    ----------
    axis : int
        1, 2 or 3 (x, y, z).
    angle : sympy.Expr
        The angle [rad].
    """
    c, s = sp.cos(angle), sp.sin(angle)
    if axis == 1:
        return sp.Matrix([[1, 0, 0], [0, c, s], [0, -s, c]])
    if axis == 2:
        return sp.Matrix([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    if axis == 3:
        return sp.Matrix([[c, s, 0], [-s, c, 0], [0, 0, 1]])
    raise ValueError(f"axis = {axis!r}: expected 1, 2 or 3")


def rotation_s_m(roll: sp.Expr = phi, pitch: sp.Expr = theta, yaw: sp.Expr = psi) -> sp.Matrix:
    """``R_s/m`` of (5.5): yaw ``psi`` about z, then pitch ``theta`` about the new y, then roll ``phi`` about x.

    Parameters
    ----------
    roll, pitch, yaw : sympy.Expr
        phi, theta, psi of s relative to m [rad].
    """
    return elementary(1, roll) * elementary(2, pitch) * elementary(3, yaw)


def rotation_m_f(bank: sp.Expr = PHI_MF, inclination: sp.Expr = THETA_MF) -> sp.Matrix:
    """``R_m/f`` of (5.5): the same sequence as ``R_s/m`` with zero yaw and the m/f angles.

    Parameters
    ----------
    bank : sympy.Expr
        phi_m/f [rad].
    inclination : sympy.Expr
        theta_m/f [rad].
    """
    return rotation_s_m(bank, inclination, sp.Integer(0))


def rotation_s_f(
    roll: sp.Expr = phi,
    pitch: sp.Expr = theta,
    yaw: sp.Expr = psi,
    bank: sp.Expr = PHI_MF,
    inclination: sp.Expr = THETA_MF,
) -> sp.Matrix:
    """``R_s/f = R_s/m R_m/f``: ground components to cart components, as used in (5.4).

    Parameters
    ----------
    roll, pitch, yaw : sympy.Expr
        phi, theta, psi of s relative to m [rad].
    bank, inclination : sympy.Expr
        phi_m/f and theta_m/f [rad].
    """
    return rotation_s_m(roll, pitch, yaw) * rotation_m_f(bank, inclination)


def rotation_g_f() -> sp.Matrix:
    """``R_g/f``: the identity, the gravitational frame being parallel to the ground frame."""
    return sp.eye(3)


def rotation_c_s(mount_pitch: sp.Expr) -> sp.Matrix:
    """``R_c/s``: the UAV body axes pitched nose-up by ``mount_pitch`` [rad] relative to the cart.

    Parameters
    ----------
    mount_pitch : sympy.Expr
        Pitch of c relative to s, positive nose up [rad].
    """
    return elementary(2, mount_pitch)
