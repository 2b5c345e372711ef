r"""Levitation law of one superconductor container over its rail (paper sections 2, 7 and 9).

The paper models the levitation load of each of the four containers as a concentrated force at the centre
of the container (section 7, (7.2)) and says only that "the smaller the gap, the greater the force"; it
names the flux-pinning effect of type-II superconductors as the next step (section 9). This module fixes a
smooth, differentiable law with that qualitative behaviour plus flux pinning, built from one measured
curve. Every symbol below is a SymPy expression (symbolic or numeric), so the law differentiates for the
Jacobians of ``cart_ode``; the only branch is the continuation below the rail top (section 5).

Gap and offset
--------------
``h`` [m] is the levitation gap of a container: the height of the underside of the container (where the
gap is measured) above the rail top surface, the plane ``z_m = 0`` of frame m, so ``h = -z_m`` of that point
(z_m points down, section 4). ``dy`` [m] is the lateral offset of the container from the centre line of its
rail, along y_m.

1. Zero-field-cooled (ZFC) reference law
-----------------------------------------
One reference disc (30 mm x 17 mm YBCO over a 1.2 T NdFeB guideway; J. Wang and S. Wang, *High
Temperature Superconducting Magnetic Levitation*, De Gruyter 2017, Table 6.1, packaged as
``catapult/data/levitation_force_vs_gap.csv``) follows closely

.. math:: F_{zfc}(h) = A \, e^{-h/\lambda},

with ``A`` [N] and ``lambda`` [m] fitted by :func:`catapult.model.levitation_fit.fit_zfc` (A ~ 131.7 N,
lambda ~ 15.0 mm, rms residual ~ 0.61 N on 6 points).

2. Scaling to one container (modelling choice)
----------------------------------------------
Each container holds ``n_discs`` discs of diameter ``d`` and thickness ``t`` (paper section 2: four
21 mm x 8 mm discs per container). The force is taken proportional to the disc's face area and, for discs
thinner than the field's penetration depth, to its thickness, and to a guideway-field factor that accounts
for the prototype's rails being weaker than the book's 1.2 T guideway:

.. math:: A_c = n_{discs} \left(\frac{d}{d_{ref}}\right)^2 \frac{t}{t_{ref}} \, f_B \, A
          = s_c \, A ,

where ``s_c`` is :func:`container_force_scale`. (An upper bound to check ``f_B`` against is the
ideal-expulsion pressure ``B^2 / (2 mu_0)`` times the disc's face area.)

3. Field-cooled frozen-image potential (flux pinning)
---------------------------------------------------
The discs are cooled at height ``h_fc`` [m] above the rail, so the flux present at cooling is pinned. In the
frozen-image picture the superconductor behaves as a diamagnetic image of the rail (repulsive, decaying
as ``exp(-h/lambda)``) plus a frozen image fixed at the cooling position whose attraction decays with the
distance ``h + h_fc`` between the rail and that image, with half the rate, and weakens when the container
moves sideways off the rail's centre line. Flux pinning away from hysteresis is conservative, so both
forces of a container derive from one potential energy ``U(h, dy)`` [J]:

.. math:: U(h, dy) = A_c \lambda \, e^{-h/\lambda}
          - 2 \lambda A_c \, e^{-(h + h_{fc})/(2\lambda)} \, g(dy),
          \qquad g(dy) = \exp\left(-\frac{c_{lat} \, dy^2}{8 \lambda^2}\right),

.. math:: F_z = -\frac{\partial U}{\partial h}, \qquad F_y = -\frac{\partial U}{\partial dy} .

On the centre line (``dy = 0``) this is the field-cooled law

.. math:: F_z(h, 0) = A_c \left[ e^{-h/\lambda} - e^{-(h + h_{fc})/(2\lambda)} \right] ,

with (checked in ``tests/test_levitation.py``):

- ``F_z(h_fc, 0) = 0``: no force at the cooling height;
- ``F_z > 0`` (repulsive) for ``h < h_fc`` and ``F_z < 0`` (attractive) for ``h > h_fc``;
- ``F_z`` decreases monotonically in ``h`` on ``0 <= h <= h_fc + 2 lambda ln 2``, where the attraction is
  largest; beyond that the attraction fades to zero (``F_z -> 0^-`` as ``h -> oo``);
- ``h_fc -> oo`` recovers the ZFC law ``A_c exp(-h/lambda)`` (no flux frozen in).

Positive ``F_z`` pushes the container away from the rail: up, along ``-z_m``.

4. Lateral guidance force
-------------------------
The pinned image pulls the container back towards the rail centre line:

.. math:: F_y = -\frac{c_{lat}}{2 \lambda} A_c \, e^{-(h + h_{fc})/(2\lambda)} \, g(dy) \, dy ,

restoring (sign opposite to ``dy``), zero at ``dy = 0``, with small-offset stiffness
``c_lat A_c exp(-(h + h_fc)/(2 lambda)) / (2 lambda)``; it is largest at ``|dy| = 2 lambda / sqrt(c_lat)``
and fades beyond (the container loses its guidance far off the rail). ``c_lat = 1`` is the lateral
curvature of a single-harmonic rail field, whose transverse wavenumber equals its vertical decay rate
``1 / (2 lambda)`` (Laplace's equation); ``c_lat`` [-] is calibrated so that at the static gap and a 5 mm
offset ``F_y / F_z`` ~ 0.13, inside the 0.12 to 0.15 reported for field-cooled samples (same book). The
lateral offset also weakens the frozen image's attraction, so ``F_z`` rises by
``-(c_lat dy^2 / (8 lambda^2))``-order terms: the vertical partner of the lateral force that makes the
field curl-free (without it a free perturbation gains energy). The lateral hysteresis reported in the book
is not modelled.

5. Validity range and continuation
----------------------------------
The fit covers 5 to 30 mm; the exponentials are used on every gap ``h >= 0`` (extrapolated between the
rail top and 5 mm, and above 30 mm where all forces fade to zero). A gap ``h < 0`` means the container's
underside is inside the rail: the simulation stops at ``h = 0`` (rail contact), but Newton and NLP
iterates may go there. For ``h < 0`` each exponential of ``U`` is replaced by its second-order Taylor
polynomial at ``h = 0`` (:func:`continued_decay`), so ``U`` is the quadratic continuation of itself:
``U``, ``F_z``, ``F_y`` and the stiffness ``dF_z/dh`` are continuous at ``h = 0``, the force grows linearly
with the penetration at the zero-gap stiffness (about 3.8 kN/m per container for the defaults), and every
value stays finite for every finite gap. Nothing is singular; the law is still conservative there.

6. Damping that fades with the gap
----------------------------------
Eddy-current and flux-motion losses are lumped into dampers per container, vertical (on the gap rate) and
lateral (on the offset rate). Their coefficients fade with the gap as the losses' field does: eddy-current
damping goes as ``B^2`` (force ``sigma B^2 V v``) and the rail field's ``B^2`` decays as the ZFC force,
``exp(-h / lambda)`` (the force is the magnetic pressure ``B^2 / (2 mu_0)``), so

.. math:: c(h) = c_{ref} \, e^{-n (h - h_{ref}) / \lambda}

(:func:`damping_coefficient`), equal to today's constant ``c_ref`` at the reference gap ``h_ref`` and for
``n = 0``; below the rail top the exponential continues as its second-order Taylor polynomial, positive for
every gap. The damping forces derive from Rayleigh's dissipation function of one container
(:func:`dissipation_function`)

.. math:: D = \tfrac12 c_z(h) \dot h^2 + \tfrac12 c_y(h) \dot{dy}^2 \ge 0, \qquad
          F_{d,z} = -\frac{\partial D}{\partial \dot h}, \quad F_{d,y} = -\frac{\partial D}{\partial \dot{dy}},

positive semi-definite in the rates because ``c_z, c_y >= 0`` everywhere: the dampers take out the power
``2 D >= 0`` and are the only dissipation of the levitation (with ``c_z = c_y = 0`` the field is conservative).

7. The rails' non-uniform field (ripple)
---------------------------------------
The rails are rows of rectangular NdFeB blocks polarized top-down (paper section 2), assembled in modules; the
paper's conclusion names the field's non-uniformness as the next step. The field dips over every block
boundary ``x_m = n p_m`` (magnet pitch ``p_m``) and more deeply over every joint between modules ``x_m = n
L_j``. ``eps(x_m, h)`` is the relative variation of the rail field's ``B^2`` (of the ZFC force, which goes
as the magnetic pressure ``B^2 / (2 mu_0)``) at the container's along-rail coordinate ``x_m`` (of its
measuring point). The diamagnetic image goes as ``B^2``, the frozen image's attraction as the rail's ``B``
times the flux frozen at cooling (to first order ``B ~ 1 + eps / 2``), so with ``U_0 = U_d + U_f`` the two
parts of section 3 the potential of a container is, conservative now in ``(x_m, h, dy)``,

.. math:: U(x_m, h, dy) = \left[1 + \varepsilon\right] U_d(h) + \left[1 + \tfrac12 \varepsilon\right]
          U_f(h, dy), \qquad
          F_x = -\frac{\partial U}{\partial x_m}, \quad F_z = -\frac{\partial U}{\partial h}, \quad
          F_y = -\frac{\partial U}{\partial dy},

.. math:: \varepsilon = -a_p \cos(k_p x_m) \, e^{-\kappa_p h}
          - d_j \frac{w_j}{w(h)} \exp\left(\frac{\cos(2 \pi x_m / L_j) - 1}{(2 \pi w(h) / L_j)^2}\right),
          \qquad w(h) = \sqrt{w_j^2 + h^2}

(:func:`field_ripple`), with ``k_p = 2 pi / p_m``. The amplitudes ``a_p`` and ``d_j`` are those of ``B^2``
at the rail top. Above the rail the field obeys Laplace's equation: a variation of wavenumber
``k_p`` along x_m on a field whose transverse structure decays at ``k_0 = 1 / (2 lambda)`` (section 4) decays
as ``exp(-sqrt(k_p^2 + k_0^2) h)``, so relative to the mean field at ``kappa_p = sqrt(k_p^2 + k_0^2) - k_0``
(continued quadratically below the rail top, as in section 5). A joint's dip is a periodic Gaussian of width
``w_j`` at the rail top (the second term is ``-d_j exp(-x^2 / (2 w_j^2))`` near ``x_m = 0`` for ``h = 0``); the
half-plane's Poisson kernel spreads it with the height, keeping its area (the flux deficit), approximated
as the Gaussian of width ``sqrt(w_j^2 + h^2)`` and depth ``d_j w_j / sqrt(w_j^2 + h^2)``. With ``a_p = d_j =
0`` the rail is uniform (``F_x = 0``) and the law is sections 1 to 6. Not modelled: the averaging of the
ripple over the discs' length inside one container (the container is one point, as in the paper) and the
flux pinned at the start moving with the cart (a drag from hysteresis).

Load of one container in frame m
--------------------------------
:func:`levitation_wrench_m` returns the force ``[F_x, F_y, F_z]_m`` acting at the container's measuring
point (the paper's concentrated force, section 7), with z_m down::

    [F_x(x_m, h, dy),  F_y(x_m, h, dy) - c_y(h) d(dy)/dt,  -(F_z(x_m, h, dy) - c_z(h) dh/dt)]

SymPy only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import sympy as sp

from catapult.contract.schema import LEVITATION

__all__ = [
    "LEVITATION_PARAMETERS",
    "RailRipple",
    "container_force",
    "container_force_scale",
    "continued_decay",
    "damping_coefficient",
    "damping_force",
    "dissipation_function",
    "field_ripple",
    "lateral_force",
    "levitation_symbols",
    "levitation_wrench_m",
    "longitudinal_force",
    "potential",
    "rail_ripple",
    "vertical_force",
    "zfc_force",
]

#: Names of the levitation parameters: the fields of the schema group :data:`catapult.contract.schema.LEVITATION`
#: (same order): ZFC fit ``A`` [N] and ``lambda`` [m]; reference disc diameter and thickness [m]; discs per
#: container [-]; disc diameter and thickness [m]; guideway field factor [-]; cooling height ``h_fc`` [m];
#: lateral coefficient ``c_lat`` [-]; vertical and lateral damping per container ``c_z``, ``c_y`` [N s/m]; the
#: ripple (section 7: amplitude [-], pitch [m], joint depth [-], spacing and width [m]); the damping's reference
#: gap [m] and fade exponent [-] (section 6).
LEVITATION_PARAMETERS: tuple[str, ...] = tuple(p.name for p in LEVITATION.params)

#: Parameters that may be zero (all others are strictly positive).
_NONNEGATIVE = {"lateral_coefficient", "vertical_damping_Nspm", "lateral_damping_Nspm", "ripple_amplitude",
                "joint_depth", "damping_fade_exponent"}


def levitation_symbols() -> dict[str, sp.Symbol]:
    """Fresh SymPy symbols for :data:`LEVITATION_PARAMETERS`, named after them, with sign assumptions."""
    return {
        name: sp.Symbol(name, nonnegative=True) if name in _NONNEGATIVE else sp.Symbol(name, positive=True)
        for name in LEVITATION_PARAMETERS
    }


def zfc_force(h: Any, A: Any, lam: Any) -> sp.Expr:
    """Zero-field-cooled reference law ``A exp(-h / lam)`` [N] of one reference disc (section 1 above).

    Parameters
    ----------
    h : sympy.Expr
        Gap [m].
    A : sympy.Expr
        Zero-gap force [N].
    lam : sympy.Expr
        Decay length [m].
    """
    h, A, lam = sp.sympify(h), sp.sympify(A), sp.sympify(lam)
    return A * sp.exp(-h / lam)


def container_force_scale(n_discs: Any, d: Any, t: Any, d_ref: Any, t_ref: Any, field_factor: Any) -> sp.Expr:
    """Dimensionless scale ``s_c = n (d / d_ref)^2 (t / t_ref) f_B`` so that ``A_c = s_c A``.

    Parameters
    ----------
    n_discs : int or sympy.Expr
        Discs per container [-].
    d, t : float or sympy.Expr
        Diameter and thickness of one disc [m].
    d_ref, t_ref : float or sympy.Expr
        Diameter and thickness of the reference disc of the ZFC data [m].
    field_factor : float or sympy.Expr
        Guideway-field factor ``f_B`` [-] (prototype rails relative to the reference guideway).
    """
    n, d, t = sp.sympify(n_discs), sp.sympify(d), sp.sympify(t)
    d_ref, t_ref, f_b = sp.sympify(d_ref), sp.sympify(t_ref), sp.sympify(field_factor)
    return n * (d / d_ref) ** 2 * (t / t_ref) * f_b


def continued_decay(h: Any, length: Any) -> sp.Expr:
    """``exp(-h / length)`` for ``h >= 0``, its second-order Taylor polynomial at ``h = 0`` below (section 5).

    ``1 - h / length + h^2 / (2 length^2)`` for ``h < 0``: value, slope and curvature are continuous at the
    rail top and the function stays finite (quadratic) for every finite gap ``h`` [m]; ``length`` [m] > 0.

    Parameters
    ----------
    h : sympy.Expr
        Gap [m].
    length : sympy.Expr
        Decay length [m].
    """
    h, length = sp.sympify(h), sp.sympify(length)
    return sp.Piecewise((sp.exp(-h / length), h >= 0), (1 - h / length + h**2 / (2 * length**2), True))


@dataclass(frozen=True)
class RailRipple:
    """The rails' periodic non-uniformity along x_m (section 7 above); SymPy expressions or numbers.

    Attributes
    ----------
    amplitude : sympy.Expr
        ``a_p`` [-]: relative amplitude of the field's ``B^2`` variation at the magnet pitch, at the rail top.
    pitch : sympy.Expr
        ``p_m`` [m]: the magnet pitch (the field dips at ``x_m = n p_m``).
    joint_depth : sympy.Expr
        ``d_j`` [-]: relative depth of ``B^2``'s dip at a joint between magnet modules, at the rail top.
    joint_spacing : sympy.Expr
        ``L_j`` [m]: spacing of the joints (at ``x_m = n L_j``).
    joint_width : sympy.Expr
        ``w_j`` [m]: width (standard deviation) of a joint's dip at the rail top.
    """

    amplitude: Any
    pitch: Any
    joint_depth: Any
    joint_spacing: Any
    joint_width: Any


def field_ripple(x: Any, h: Any, lam: Any, ripple: RailRipple) -> sp.Expr:
    """Relative variation ``eps(x_m, h)`` [-] of the rail field's ``B^2`` along the rails (section 7 above).

    ``eps = -a_p cos(2 pi x / p_m) E(h) - d_j (w_j / w(h)) exp((cos(2 pi x / L_j) - 1) / (2 pi w(h) / L_j)^2)``
    with ``w(h) = sqrt(w_j^2 + h^2)`` and ``E(h) = exp(-kappa_p h)`` (continued quadratically below the rail
    top, :func:`continued_decay`), ``kappa_p = sqrt(k_p^2 + k_0^2) - k_0``, ``k_p = 2 pi / p_m``,
    ``k_0 = 1 / (2 lam)`` (Laplace's equation above the rail).

    Parameters
    ----------
    x : sympy.Expr or float
        Along-rail coordinate x_m of the container's measuring point [m].
    h : sympy.Expr or float
        Gap [m].
    lam : sympy.Expr or float
        Decay length of the ZFC force [m] (the field's transverse decay rate is ``1 / (2 lam)``).
    ripple : RailRipple
        Amplitude, pitch and joints.
    """
    x, h, lam = sp.sympify(x), sp.sympify(h), sp.sympify(lam)
    a_p, pitch, depth, spacing, width = (sp.sympify(v) for v in (ripple.amplitude, ripple.pitch, ripple.joint_depth,
                                                                 ripple.joint_spacing, ripple.joint_width))
    k_0, k_p = 1 / (2 * lam), 2 * sp.pi / pitch
    kappa = sp.sqrt(k_p**2 + k_0**2) - k_0
    harmonic = a_p * sp.cos(k_p * x) * continued_decay(h, 1 / kappa)
    spread = sp.sqrt(width**2 + h**2)
    joint = depth * width / spread * sp.exp((sp.cos(2 * sp.pi * x / spacing) - 1) / (2 * sp.pi * spread / spacing) ** 2)
    return -harmonic - joint


def _images(h: sp.Expr, dy: sp.Expr, A_c: sp.Expr, lam: sp.Expr, h_fc: sp.Expr, c_lat: sp.Expr
            ) -> tuple[sp.Expr, sp.Expr]:
    """The diamagnetic and the frozen image's parts of ``U_0`` [J] (the second negative: attraction)."""
    diamagnetic = A_c * lam * continued_decay(h, lam)
    frozen = 2 * lam * A_c * sp.exp(-h_fc / (2 * lam)) * continued_decay(h, 2 * lam)
    return diamagnetic, -frozen * sp.exp(-c_lat * dy**2 / (8 * lam**2))


def potential(h: Any, dy: Any, A_c: Any, lam: Any, h_fc: Any, c_lat: Any, x: Any = 0,
              ripple: RailRipple | None = None) -> sp.Expr:
    """Elastic potential energy ``U(x_m, h, dy)`` [J] of one container (sections 3 to 5 and 7 above).

    ``U_0 = A_c lam D(h, lam) - 2 lam A_c exp(-h_fc / (2 lam)) D(h, 2 lam) exp(-c_lat dy^2 / (8 lam^2))``,
    where ``D(h, l)`` is ``exp(-h / l)`` continued quadratically below the rail top (:func:`continued_decay`);
    over a rippled rail the diamagnetic part (first term) is scaled by ``1 + eps(x_m, h)`` and the frozen
    image's (second) by ``1 + eps / 2`` (:func:`field_ripple`); on a uniform rail (``ripple`` None, the
    default) ``U = U_0``.

    Parameters
    ----------
    h : sympy.Expr or float
        Gap [m] (underside of the container above the rail top).
    dy : sympy.Expr or float
        Lateral offset from the rail centre line [m].
    A_c : sympy.Expr or float
        Container coefficient [N] (:func:`container_force`).
    lam : sympy.Expr or float
        Decay length [m].
    h_fc : sympy.Expr or float
        Field-cooling height [m].
    c_lat : sympy.Expr or float
        Lateral coefficient [-].
    x : sympy.Expr or float
        Along-rail coordinate x_m of the container [m] (used with ``ripple`` only).
    ripple : RailRipple, optional
        The rails' non-uniformity; None for a uniform rail.
    """
    h, dy, A_c, lam, h_fc, c_lat = (sp.sympify(v) for v in (h, dy, A_c, lam, h_fc, c_lat))
    diamagnetic, frozen = _images(h, dy, A_c, lam, h_fc, c_lat)
    if ripple is None:
        return diamagnetic + frozen
    eps = field_ripple(x, h, lam, ripple)
    return (1 + eps) * diamagnetic + (1 + eps / 2) * frozen


def vertical_force(h: Any, A_c: Any, lam: Any, h_fc: Any, dy: Any = 0, c_lat: Any = 0, x: Any = 0,
                   ripple: RailRipple | None = None) -> sp.Expr:
    """Field-cooled levitation force of one container [N], positive away from the rail: ``-dU/dh``.

    On the centre line (``dy = 0``, the default) of a uniform rail and for ``h >= 0``:
    ``F_z = A_c [exp(-h / lam) - exp(-(h + h_fc) / (2 lam))]`` with gap ``h`` [m], container coefficient
    ``A_c`` [N], decay length ``lam`` [m] and cooling height ``h_fc`` [m]. ``dy`` [m] and ``c_lat`` [-]
    are the lateral offset and coefficient, ``x`` [m] and ``ripple`` the rail's ripple (:func:`potential`).

    Parameters
    ----------
    h : sympy.Expr
        Gap [m].
    A_c : sympy.Expr
        Container coefficient [N].
    lam : sympy.Expr
        Decay length [m].
    h_fc : sympy.Expr
        Field-cooling height [m].
    dy : sympy.Expr
        Lateral offset [m] (0 by default).
    c_lat : sympy.Expr
        Lateral coefficient [-] (0 by default).
    x : sympy.Expr
        Along-rail coordinate [m] (0 by default).
    ripple : RailRipple, optional
        The rails' non-uniformity (None: uniform).
    """
    g = sp.Dummy("h", real=True)
    return -sp.diff(potential(g, dy, A_c, lam, h_fc, c_lat, x, ripple), g).subs(g, sp.sympify(h))


def lateral_force(h: Any, dy: Any, A_c: Any, lam: Any, h_fc: Any, c_lat: Any, x: Any = 0,
                  ripple: RailRipple | None = None) -> sp.Expr:
    """Lateral guidance force of one container [N] along y_m (restoring): ``-dU/d(dy)``.

    For ``h >= 0`` over a uniform rail:
    ``F_y = -(c_lat / (2 lam)) A_c exp(-(h + h_fc) / (2 lam)) exp(-c_lat dy^2 / (8 lam^2)) dy``
    with offset ``dy`` [m] from the rail centre line and lateral coefficient ``c_lat`` [-]; over a rippled
    rail times ``1 + eps(x_m, h)``.

    Parameters
    ----------
    h : sympy.Expr
        Gap [m].
    dy : sympy.Expr
        Lateral offset [m].
    A_c : sympy.Expr
        Container coefficient [N].
    lam : sympy.Expr
        Decay length [m].
    h_fc : sympy.Expr
        Field-cooling height [m].
    c_lat : sympy.Expr
        Lateral coefficient [-].
    x : sympy.Expr
        Along-rail coordinate [m] (0 by default).
    ripple : RailRipple, optional
        The rails' non-uniformity (None: uniform).
    """
    y = sp.Dummy("dy", real=True)
    return -sp.diff(potential(h, y, A_c, lam, h_fc, c_lat, x, ripple), y).subs(y, sp.sympify(dy))


def longitudinal_force(x: Any, h: Any, dy: Any, A_c: Any, lam: Any, h_fc: Any, c_lat: Any,
                       ripple: RailRipple | None) -> sp.Expr:
    """Force of the rippled field on one container along x_m [N]: ``-dU/dx_m`` (zero over a uniform rail).

    Parameters
    ----------
    x : sympy.Expr
        Along-rail coordinate x_m of the container [m].
    h : sympy.Expr
        Gap [m].
    dy : sympy.Expr
        Lateral offset [m].
    A_c : sympy.Expr
        Container coefficient [N].
    lam : sympy.Expr
        Decay length [m].
    h_fc : sympy.Expr
        Field-cooling height [m].
    c_lat : sympy.Expr
        Lateral coefficient [-].
    ripple : RailRipple or None
        The rails' non-uniformity (None: uniform, the force is 0).
    """
    if ripple is None:
        return sp.S.Zero
    s = sp.Dummy("x", real=True)
    return -sp.diff(potential(h, dy, A_c, lam, h_fc, c_lat, s, ripple), s).subs(s, sp.sympify(x))


def _continued_exp(h: sp.Expr, rate: sp.Expr) -> sp.Expr:
    """``exp(-rate h)`` for ``h >= 0``, ``1 - rate h + (rate h)^2 / 2`` below (positive for every ``h``)."""
    return sp.Piecewise((sp.exp(-rate * h), h >= 0), (1 - rate * h + (rate * h) ** 2 / 2, True))


def damping_coefficient(h: Any, c_ref: Any, h_ref: Any, fade: Any, lam: Any) -> sp.Expr:
    """Damping coefficient ``c(h) = c_ref exp(-n (h - h_ref) / lam)`` [N s/m] of one container (section 6).

    For ``h < 0`` the exponential in ``h`` continues as its second-order Taylor polynomial at the rail top, so
    ``c(h) >= 0`` for every gap (``> 0`` when ``c_ref > 0``); ``c(h_ref) = c_ref`` and ``n = 0`` gives ``c_ref``.

    Parameters
    ----------
    h : sympy.Expr
        Gap [m].
    c_ref : sympy.Expr
        Coefficient at the reference gap [N s/m].
    h_ref : sympy.Expr
        Reference gap [m].
    fade : sympy.Expr
        Fade exponent ``n`` [-] (1: the losses go as the field's ``B^2``).
    lam : sympy.Expr
        Decay length of the ZFC force [m].
    """
    h, c_ref, h_ref, fade, lam = (sp.sympify(v) for v in (h, c_ref, h_ref, fade, lam))
    rate = fade / lam
    return c_ref * sp.exp(rate * h_ref) * _continued_exp(h, rate)


def dissipation_function(h: Any, hdot: Any, dydot: Any, params: Mapping[str, Any] | Any) -> sp.Expr:
    """Rayleigh's dissipation function ``D = c_z(h) hdot^2 / 2 + c_y(h) dydot^2 / 2`` [W] of one container.

    The damping forces are ``-dD/d(hdot)`` and ``-dD/d(dydot)`` (:func:`levitation_wrench_m`); they take out
    the power ``2 D >= 0``.

    Parameters
    ----------
    h : sympy.Expr
        Gap [m].
    hdot, dydot : sympy.Expr
        Gap rate and lateral offset rate [m/s].
    params : Mapping[str, Any] or object
        The values or symbols of :data:`LEVITATION_PARAMETERS`.
    """
    h, hdot, dydot = sp.sympify(h), sp.sympify(hdot), sp.sympify(dydot)
    fade = [_get(params, n) for n in ("damping_reference_gap_m", "damping_fade_exponent", "decay_length_m")]
    c_z = damping_coefficient(h, _get(params, "vertical_damping_Nspm"), *fade)
    c_y = damping_coefficient(h, _get(params, "lateral_damping_Nspm"), *fade)
    return c_z * hdot**2 / 2 + c_y * dydot**2 / 2


def damping_force(rate: Any, c: Any) -> sp.Expr:
    """Linear damping force ``-c * rate`` [N] (``rate`` [m/s], ``c`` [N s/m]), opposing the rate.

    Parameters
    ----------
    rate : sympy.Expr
        Gap or offset rate [m/s].
    c : sympy.Expr
        Damping coefficient [N s/m].
    """
    return -sp.sympify(c) * sp.sympify(rate)


def _get(params: Mapping[str, Any] | Any, name: str) -> sp.Expr:
    if isinstance(params, Mapping):
        if name not in params:
            raise KeyError(f"levitation parameter {name!r} missing; expected keys {LEVITATION_PARAMETERS}")
        return sp.sympify(params[name])
    if not hasattr(params, name):
        raise KeyError(f"levitation parameter {name!r} missing from {type(params).__name__}")
    return sp.sympify(getattr(params, name))


def container_force(params: Mapping[str, Any] | Any) -> sp.Expr:
    """Container coefficient ``A_c = s_c A`` [N] from the levitation parameters (names of
    :data:`LEVITATION_PARAMETERS`, a mapping or an object with those attributes).

    Parameters
    ----------
    params : mapping or object
        Values or symbols of :data:`LEVITATION_PARAMETERS` (a mapping or an object with those attributes).
    """
    scale = container_force_scale(
        _get(params, "discs_per_container"),
        _get(params, "disc_diameter_m"),
        _get(params, "disc_thickness_m"),
        _get(params, "reference_disc_diameter_m"),
        _get(params, "reference_disc_thickness_m"),
        _get(params, "field_factor"),
    )
    return scale * _get(params, "reference_force_N")


def rail_ripple(params: Mapping[str, Any] | Any) -> RailRipple:
    """The :class:`RailRipple` of the levitation parameters (names of :data:`LEVITATION_PARAMETERS`).

    Parameters
    ----------
    params : mapping or object
        Values or symbols of :data:`LEVITATION_PARAMETERS`.
    """
    names = ("ripple_amplitude", "ripple_pitch_m", "joint_depth", "joint_spacing_m", "joint_width_m")
    return RailRipple(*(_get(params, n) for n in names))


def levitation_wrench_m(h: Any, hdot: Any, dy: Any, dydot: Any, params: Mapping[str, Any] | Any,
                        x: Any = 0) -> sp.Matrix:
    """Levitation force of one container in frame m (z_m down), applied at the container's gap point.

    Parameters
    ----------
    h, hdot : sympy.Expr or float
        Gap [m] (height of the container underside above the rail top plane z_m = 0) and its rate [m/s].
    dy, dydot : sympy.Expr or float
        Lateral offset from the rail centre line along y_m [m] and its rate [m/s].
    params : Mapping[str, Any] or object
        The values or symbols of :data:`LEVITATION_PARAMETERS` (for example :func:`levitation_symbols`,
        or a ``catapult.model.parameters.Levitation`` instance).
    x : sympy.Expr or float
        Along-rail coordinate x_m of the container's measuring point [m], where the ripple is felt.

    Returns
    -------
    sympy.Matrix, shape (3, 1)
        ``[F_x, F_y - c_y(h) dydot, -(F_z - c_z(h) hdot)]`` [N]: the vertical component is negative (up) when
        the force is repulsive; the damping terms are ``-dD/d(rate)`` of :func:`dissipation_function`.
    """
    a_c = container_force(params)
    lam = _get(params, "decay_length_m")
    h_fc = _get(params, "field_cooling_height_m")
    c_lat = _get(params, "lateral_coefficient")
    ripple = rail_ripple(params)
    rates = sp.Dummy("hdot", real=True), sp.Dummy("dydot", real=True)
    dissipation = dissipation_function(h, *rates, params)
    at_rates = {rates[0]: sp.sympify(hdot), rates[1]: sp.sympify(dydot)}
    damp_z, damp_y = (-sp.diff(dissipation, r).subs(at_rates) for r in rates)
    f_x = longitudinal_force(x, h, dy, a_c, lam, h_fc, c_lat, ripple)
    f_y = lateral_force(h, dy, a_c, lam, h_fc, c_lat, x, ripple) + damp_y
    f_z = vertical_force(h, a_c, lam, h_fc, dy, c_lat, x, ripple) + damp_z
    return sp.Matrix([f_x, f_y, -f_z])
