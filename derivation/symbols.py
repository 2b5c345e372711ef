"""Symbols shared by the whole derivation, named and ordered by the contract's layouts.

The orders are :data:`catapult.contract.model.STATE`, :data:`catapult.contract.model.WRENCH` and
:data:`catapult.contract.model.MASS`:

State of a rigid body (12)::

    x = [x_f, y_f, z_f, phi, theta, psi, U, V, W, P, Q, R]

position of the pole in frame f [m], quasi-Euler angles of frame s relative to frame m [rad] (roll, pitch,
yaw), body-frame linear velocity (5.2) [m/s] and angular velocity (5.3) [rad/s].

Body wrench (6): ``[X, Y, Z, L, M, N]``, forces [N] then torques about the pole [N m], in frame s.

Mass properties about the pole (10): ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]``: mass [kg],
static moments S = m r_c [kg m] (r_c the centre of mass seen from the pole), moments and products of
inertia [kg m^2] with the inertia tensor ``[[I_x, -I_xy, -I_xz], [-I_xy, I_y, -I_yz], [-I_xz, -I_yz, I_z]]``
as in (6.4).
"""

from __future__ import annotations

import sympy as sp

from catapult.contract.model import MASS as MASS_LAYOUT
from catapult.contract.model import STATE as STATE_LAYOUT
from catapult.contract.model import WRENCH as WRENCH_LAYOUT

__all__ = [
    "ANGLES",
    "ANGLE_RATES",
    "MASS",
    "NU",
    "NU_DOT",
    "POSITION",
    "STATE",
    "WRENCH",
    "inertia_tensor",
    "mass_symbols",
    "skew",
    "static_moment",
]

#: Position of the pole in frame f [m]; quasi-Euler angles of s relative to m [rad] (roll, pitch, yaw);
#: body-frame velocities (5.2), (5.3): one real symbol per entry of the contract's state layout.
x_f, y_f, z_f, phi, theta, psi, U, V, W, P, Q, R = STATE_LAYOUT.sympy_symbols()

POSITION = sp.Matrix([x_f, y_f, z_f])
ANGLES = sp.Matrix([phi, theta, psi])
ANGLE_RATES = sp.Matrix(sp.symbols("phidot thetadot psidot", real=True))
NU = sp.Matrix([U, V, W, P, Q, R])
NU_DOT = sp.Matrix([sp.Symbol(f"{s}dot", real=True) for s in NU])
STATE = sp.Matrix([*POSITION, *ANGLES, *NU])
WRENCH = sp.Matrix(WRENCH_LAYOUT.sympy_symbols())


def mass_symbols(suffix: str = "") -> sp.Matrix:
    """Return the 10 mass-property symbols ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]``.

    Parameters
    ----------
    suffix : str
        Appended to every name (for example ``"_B"`` for the UAV), so several bodies can coexist.
    """
    syms = [sp.Symbol(n + suffix, real=True) for n in MASS_LAYOUT.flat_names]
    syms[0] = sp.Symbol("m" + suffix, positive=True)
    return sp.Matrix(syms)


#: Mass properties of the body about its pole, in the order of :data:`catapult.contract.model.MASS`.
MASS = mass_symbols()


def skew(v: sp.Matrix) -> sp.Matrix:
    """Cross-product matrix: ``skew(a) * b == a.cross(b)`` for 3-vectors.

    Parameters
    ----------
    v : sympy.Matrix
        A 3-vector.
    """
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def static_moment(mass: sp.Matrix) -> sp.Matrix:
    """Static moments ``S = m r_c`` [kg m] from a 10-vector of mass properties.

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    """
    return sp.Matrix(mass[1:4])


def inertia_tensor(mass: sp.Matrix) -> sp.Matrix:
    """Inertia tensor about the pole [kg m^2] from a 10-vector of mass properties (sign convention of (6.4)).

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    """
    ix, iy, iz, ixy, ixz, iyz = mass[4:10]
    return sp.Matrix([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]])
