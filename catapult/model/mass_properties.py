"""Mass properties of a rigid body about a pole, in body axes (paper section 6, (6.4)).

The 10-vector order is the contract's (:data:`catapult.contract.model.MASS`) and that of :mod:`derivation.symbols`::

    [m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]

mass ``m`` [kg], static moments ``S = m r_c`` [kg m] (``r_c`` the centre of mass seen from the pole, in the
body axes), moments and products of inertia about the pole [kg m^2], with the inertia tensor of (6.4)::

    I = [[ I_x,  -I_xy, -I_xz],
         [-I_xy,  I_y,  -I_yz],
         [-I_xz, -I_yz,  I_z ]]

The paper lumps the cart and the UAV into one rigid body about one pole (section 6); :meth:`MassProperties.
__add__`, :meth:`~MassProperties.shifted` and :meth:`~MassProperties.rotated` do that bookkeeping.

Validation (:func:`check_mass_properties`) requires a positive finite mass, finite static moments, a
symmetric inertia tensor, and a *central* inertia (about the centre of mass) that is positive definite with
principal moments satisfying the triangle inequalities ``I_3 <= I_1 + I_2`` (each moment at most the sum of
the other two), as every physical mass distribution does. Rounding is allowed for with a relative tolerance
of 1e-12 of the trace of the given inertia tensor: the central inertia is computed from the pole inertia by
the parallel-axis theorem, whose cancellation error is a few machine epsilons (2.2e-16) of that trace.

NumPy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from catapult.contract.model import MASS

__all__ = ["MassProperties", "check_mass_properties", "inertia_from_vector", "parallel_axis_term"]

#: Relative tolerance of the symmetry, definiteness and triangle-inequality checks (see the module docstring).
RELATIVE_TOLERANCE = 1e-12


def parallel_axis_term(mass: float, offset: ArrayLike) -> np.ndarray:
    """Steiner term ``m (|r|^2 E - r r^T)`` [kg m^2] of a point mass ``m`` [kg] at ``offset`` r [m].

    Parameters
    ----------
    mass : float
        The point mass m [kg].
    offset : array_like
        Its position r [m] (3).
    """
    r = np.asarray(offset, dtype=float)
    return mass * (float(r @ r) * np.eye(3) - np.outer(r, r))


#: Positions in the mass-property vector (:data:`catapult.contract.model.MASS`): the mass, the static moments
#: and the six moments and products of inertia.
_MASS, _STATIC, _INERTIA = MASS.index("m"), MASS.span("S_x", "S_z"), MASS.span("I_x", "I_yz")


def inertia_from_vector(ix: float, iy: float, iz: float, ixy: float, ixz: float, iyz: float) -> np.ndarray:
    """Inertia tensor [kg m^2] from moments and products of inertia, sign convention of (6.4).

    Parameters
    ----------
    ix, iy, iz : float
        Moments of inertia I_x, I_y, I_z [kg m^2].
    ixy, ixz, iyz : float
        Products of inertia I_xy, I_xz, I_yz, sign convention of (6.4) [kg m^2].
    """
    return np.array([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]], dtype=float)


def _fmt(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in values) + ")"


def check_mass_properties(
    mass: float, static_moment: ArrayLike, inertia: ArrayLike, *, name: str = "body"
) -> None:
    """Raise ``ValueError`` unless the mass properties describe a physical rigid body.

    Parameters
    ----------
    mass : float
        Mass [kg]; must be finite and > 0.
    static_moment : array_like, shape (3,)
        ``S = m r_c`` [kg m]; must be finite.
    inertia : array_like, shape (3, 3)
        Inertia tensor about the pole [kg m^2]; must be finite and symmetric, and its central part
        ``I - m (|r_c|^2 E - r_c r_c^T)`` positive definite with principal moments satisfying the
        triangle inequalities.
    name : str
        Name of the body, used in the error messages (for example ``"cart"`` or ``"uav"``).

    Raises
    ------
    ValueError
        Naming the body, the offending quantity and its value.
    """
    if isinstance(mass, bool) or not isinstance(mass, int | float | np.floating | np.integer):
        raise ValueError(f"{name} mass = {mass!r}: expected a positive finite mass in kg")
    m = float(mass)
    if not (np.isfinite(m) and m > 0.0):
        raise ValueError(f"{name} mass = {m!r} kg: expected a positive finite mass")
    s = np.asarray(static_moment, dtype=float)
    if s.shape != (3,):
        raise ValueError(f"{name} static moment has shape {s.shape}: expected (3,)")
    if not np.all(np.isfinite(s)):
        raise ValueError(f"{name} static moment = {_fmt(s)} kg m: expected finite values")
    inertia_arr = np.asarray(inertia, dtype=float)
    if inertia_arr.shape != (3, 3):
        raise ValueError(f"{name} inertia has shape {inertia_arr.shape}: expected (3, 3)")
    if not np.all(np.isfinite(inertia_arr)):
        raise ValueError(f"{name} inertia = {inertia_arr.tolist()} kg m^2: expected finite values")
    scale = float(np.max(np.abs(inertia_arr)))
    asym = float(np.max(np.abs(inertia_arr - inertia_arr.T)))
    if asym > RELATIVE_TOLERANCE * scale:
        raise ValueError(
            f"{name} inertia = {inertia_arr.tolist()} kg m^2 is not symmetric (largest difference {asym:.3g})"
        )
    sym = 0.5 * (inertia_arr + inertia_arr.T)
    central = sym - parallel_axis_term(m, s / m)
    moments = np.linalg.eigvalsh(0.5 * (central + central.T))  # ascending
    tol = RELATIVE_TOLERANCE * max(abs(float(np.trace(sym))), float(np.trace(np.abs(central))))
    if moments[0] <= tol:
        raise ValueError(
            f"{name} central inertia principal moments {_fmt(moments)} kg m^2 are not all positive: "
            "expected a positive definite central inertia"
        )
    i1, i2, i3 = moments
    if i3 > i1 + i2 + tol:
        raise ValueError(
            f"{name} central inertia principal moments {_fmt(moments)} kg m^2 violate the triangle "
            "inequality I_3 <= I_1 + I_2"
        )


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass properties of a rigid body about a pole, in body axes (order of the contract, (6.4)).

    Attributes
    ----------
    mass : float
        Mass m [kg].
    static_moment : numpy.ndarray, shape (3,)
        Static moments ``S = m r_c`` [kg m], ``r_c`` the centre of mass seen from the pole, in body axes.
    inertia : numpy.ndarray, shape (3, 3)
        Inertia tensor about the pole [kg m^2], ``[[I_x, -I_xy, -I_xz], [-I_xy, I_y, -I_yz],
        [-I_xz, -I_yz, I_z]]``.

    Notes
    -----
    The arrays are stored as read-only copies; the inertia is symmetrised (after the symmetry check), so
    :meth:`to_vector` and :meth:`from_vector` round-trip exactly. Equality (``==``) is exact equality of all
    entries; use :meth:`isclose` for a tolerance.
    """

    mass: float
    static_moment: np.ndarray
    inertia: np.ndarray

    def __post_init__(self) -> None:
        s = np.array(self.static_moment, dtype=float)
        inertia = np.array(self.inertia, dtype=float)
        check_mass_properties(self.mass, s, inertia)
        inertia = 0.5 * (inertia + inertia.T)
        s.setflags(write=False)
        inertia.setflags(write=False)
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "static_moment", s)
        object.__setattr__(self, "inertia", inertia)

    # -- construction -----------------------------------------------------------------------------------
    @classmethod
    def from_centroidal(cls, mass: float, com: ArrayLike, central_inertia: ArrayLike) -> MassProperties:
        """Build from the centre of mass and the central inertia (parallel-axis theorem).

        Parameters
        ----------
        mass : float
            Mass [kg].
        com : array_like, shape (3,)
            Centre of mass seen from the pole, in body axes [m].
        central_inertia : array_like, shape (3, 3)
            Inertia about the centre of mass, in body axes [kg m^2].

        Returns
        -------
        MassProperties
            About the pole: ``S = m r``, ``I_O = I_G + m (|r|^2 E - r r^T)``.
        """
        r = np.asarray(com, dtype=float)
        if r.shape != (3,):
            raise ValueError(f"centre of mass has shape {r.shape}: expected (3,)")
        m = float(mass)
        return cls(m, m * r, np.asarray(central_inertia, dtype=float) + parallel_axis_term(m, r))

    @classmethod
    def from_vector(cls, vector: ArrayLike, *, name: str = "body") -> MassProperties:
        """Build from the 10-vector ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]``.

        Parameters
        ----------
        vector : array_like, shape (10,)
            Mass properties about the pole (units in the module docstring).
        name : str
            Name of the body used in validation messages.
        """
        v = np.asarray(vector, dtype=float)
        if v.shape != (MASS.size,):
            raise ValueError(f"{name} mass-property vector has shape {v.shape}: expected ({MASS.size},)")
        inertia = inertia_from_vector(*v[_INERTIA])
        check_mass_properties(float(v[_MASS]), v[_STATIC], inertia, name=name)
        return cls(float(v[_MASS]), v[_STATIC], inertia)

    def to_vector(self) -> np.ndarray:
        """The 10-vector ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` (units in the module doc)."""
        i = self.inertia
        return np.array(MASS.pack({
            "m": self.mass, **dict(zip(MASS.names[_STATIC], self.static_moment, strict=True)),
            "I_x": i[0, 0], "I_y": i[1, 1], "I_z": i[2, 2], "I_xy": -i[0, 1], "I_xz": -i[0, 2], "I_yz": -i[1, 2],
        }), dtype=float)

    # -- derived quantities -----------------------------------------------------------------------------
    @property
    def centre_of_mass(self) -> np.ndarray:
        """Centre of mass seen from the pole, ``r_c = S / m`` [m], body axes."""
        return self.static_moment / self.mass

    @property
    def central_inertia(self) -> np.ndarray:
        """Inertia about the centre of mass [kg m^2], body axes: ``I_O - m (|r_c|^2 E - r_c r_c^T)``."""
        return self.inertia - parallel_axis_term(self.mass, self.centre_of_mass)

    # -- transformations --------------------------------------------------------------------------------
    def shifted(self, new_pole: ArrayLike) -> MassProperties:
        """The same body about another pole.

        Parameters
        ----------
        new_pole : array_like, shape (3,)
            Position of the new pole seen from the current pole, in body axes [m].
        """
        p = np.asarray(new_pole, dtype=float)
        return MassProperties.from_centroidal(self.mass, self.centre_of_mass - p, self.central_inertia)

    def rotated(self, rotation: ArrayLike) -> MassProperties:
        """The same body and pole, described in rotated axes.

        Parameters
        ----------
        rotation : array_like, shape (3, 3)
            Proper orthogonal matrix ``R_new/old`` mapping components in the current axes to components in
            the new axes (``v_new = R v_old``, the convention of ``R_s/m`` in (5.4)).

        Returns
        -------
        MassProperties
            ``S_new = R S``, ``I_new = R I R^T``.
        """
        r = np.asarray(rotation, dtype=float)
        if r.shape != (3, 3):
            raise ValueError(f"rotation has shape {r.shape}: expected (3, 3)")
        if not np.allclose(r @ r.T, np.eye(3), rtol=0.0, atol=1e-9) or np.linalg.det(r) <= 0.0:
            raise ValueError("rotation is not a proper orthogonal matrix (R R^T = E, det R = +1)")
        return MassProperties(self.mass, r @ self.static_moment, r @ self.inertia @ r.T)

    def __add__(self, other: MassProperties) -> MassProperties:
        """Two bodies lumped into one, both given about the same pole and in the same axes (section 6)."""
        if not isinstance(other, MassProperties):
            return NotImplemented
        return MassProperties(
            self.mass + other.mass, self.static_moment + other.static_moment, self.inertia + other.inertia
        )

    # -- comparison -------------------------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MassProperties):
            return NotImplemented
        return bool(np.array_equal(self.to_vector(), other.to_vector()))

    __hash__ = None  # type: ignore[assignment]  # holds arrays; equality is by value

    def isclose(self, other: MassProperties, *, rtol: float = 1e-12, atol: float = 0.0) -> bool:
        """Whether the 10-vectors agree to ``rtol`` relative to the largest inertia scale, plus ``atol``.

        Parameters
        ----------
        other : MassProperties
            The body to compare with.
        rtol : float
            Relative tolerance, relative to the largest inertia scale.
        atol : float
            Absolute tolerance.
        """
        a, b = self.to_vector(), other.to_vector()
        scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))))
        return bool(np.all(np.abs(a - b) <= atol + rtol * scale))
