"""The second formulation of section 6: cart and UAV as two bodies joined by a compliant hook.

The paper (section 6) says the momentum laws "can be applied in two ways": the pair as one rigid body
(:func:`derivation.model.cart_model`), or the momenta and angular momenta of the UAV and of the cart written
separately. This module derives the second way from the same laws, reusing each body's parts:

* the cart: :func:`derivation.model.cart_alone_model` (its own mass properties about its centre of mass, the
  loads (7.2): gravity, motor, levitation, drag), state ``x`` (12) of the contract;
* the UAV: :func:`derivation.model.uav_model` (its mass properties about its own centre of mass in axes c,
  the loads (7.3): gravity, aerodynamics, propeller; controls neutral, ``delta_e = 0``, while attached),
  state ``x_B`` (12) in the free-flight convention of ``uav_ode`` (pole at its centre of mass, axes c,
  angles relative to m), so that the UAV's state at the hook's opening is the same vector;
* each body obeys (6.3) ``M nu_dot + K M nu = Q`` about its own pole (:func:`derivation.newton_euler.derive`,
  composed in the export), with (5.4), (5.6) for its pose;
* the hook and cradle: a stiff spring-damper in six directions. Its deflection ``e = [d; theta]`` is a
  function of the two poses only: ``d`` the position of the UAV's hook point relative to the cradle point
  (the hook point of the cart, ``uav.hook_*``) in the cradle's axes (axes c of the undeflected mounting,
  ``R_c/s R_s/f``), and ``theta`` the small rotation vector of the UAV's axes relative to the cradle's
  (``R_rel = R_c/f R_cr/f^T = E - [theta]x`` to first order, so ``theta = vee(R_rel^T - R_rel) / 2``).

The hook's loads follow from the principle of virtual work, not from a hand-written force law: with the
potential ``V = 1/2 e^T K e`` and Rayleigh's dissipation ``D = 1/2 edot^T C edot`` (``K``, ``C`` diagonal:
``uav.hook_stiffness_Npm``, ``uav.hook_rotational_stiffness_Nmprad``, ``uav.hook_damping_Nspm``,
``uav.hook_rotational_damping_Nmsprad``), and ``edot = J_b nu_b`` summed over the bodies
(``J_b = d edot / d nu_b``, from ``e``'s Jacobian and the kinematics (5.4), (5.6)), the wrench on body ``b``
(forces in its axes, torques about its pole: the loads conjugate to its quasi-velocities ``nu_b``) is

    Q_hook,b = -J_b^T (K e + C edot).

``V`` depends on the relative pose only, so the two hook wrenches balance (action and reaction, no net force
or torque on the pair) and the hook's power is ``-dV/dt - edot^T C edot``: the bookkeeping the tests close.
As ``K`` grows the UAV follows the cradle and the accelerations tend to those of the one-body model, the
deflection and the error as ``1/K`` (the quasi-static deflection ``e = K^-1 Q^SB``).

The release is the hook opening: the two bodies continue as ``cart_alone_ode`` and ``uav_ode``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from catapult.contract import model as contract_model
from derivation import loads, model
from derivation.frames import rotation_s_f
from derivation.loads import param
from derivation.symbols import NU, POSITION, STATE

__all__ = [
    "C_SYM",
    "E_SYM",
    "J_CART_SYM",
    "J_UAV_SYM",
    "K_SYM",
    "LEVER_SYM",
    "STATE_B",
    "HookLaw",
    "HookModel",
    "TwoBodyModel",
    "hook",
    "hook_law",
    "hook_stiffness",
    "two_body_model",
]

#: The UAV's state while attached, in the free-flight convention of ``uav_ode`` (suffix ``_B``).
STATE_B = sp.Matrix([sp.Symbol(f"{s}_B", real=True) for s in STATE])
_NU_B = sp.Matrix(STATE_B[contract_model.STATE.span("U", "R")])
_POSE = contract_model.STATE.span("x_f", "psi")


def _vee(a: sp.Matrix) -> sp.Matrix:
    """The vector of a skew-symmetric matrix: ``_vee(skew(v)) == v``."""
    return sp.Matrix([a[2, 1], a[0, 2], a[1, 0]])


def hook_stiffness() -> tuple[sp.Matrix, sp.Matrix]:
    """Diagonals of ``K`` and ``C`` of the hook, translations then rotations [N/m, N m/rad; N s/m, N m s/rad]."""
    k_t, k_r = param("uav.hook_stiffness_Npm"), param("uav.hook_rotational_stiffness_Nmprad")
    c_t, c_r = param("uav.hook_damping_Nspm"), param("uav.hook_rotational_damping_Nmsprad")
    return sp.Matrix([k_t] * 3 + [k_r] * 3), sp.Matrix([c_t] * 3 + [c_r] * 3)


#: Generic symbols of the hook law (:func:`hook_law`): the deflection, the two Jacobians ``J_b`` (row-major),
#: the two bodies' speeds and the diagonals of ``K`` and ``C``.
E_SYM = sp.Matrix(sp.symbols("e_1:7", real=True))
J_CART_SYM = sp.Matrix(6, 6, sp.symbols("Jc_1:37", real=True))
J_UAV_SYM = sp.Matrix(6, 6, sp.symbols("Ju_1:37", real=True))
K_SYM = sp.Matrix(sp.symbols("k_1:7", real=True))
C_SYM = sp.Matrix(sp.symbols("c_1:7", real=True))
LEVER_SYM = sp.Matrix(sp.symbols("r_h_1:4", real=True))


@dataclass(frozen=True)
class HookModel:
    """The hook's geometry in the states of both bodies (the loads follow from :func:`hook_law`).

    Attributes
    ----------
    deflection : sympy.Matrix
        ``e = [d_x, d_y, d_z, theta_x, theta_y, theta_z]`` [m, rad], in the cradle's axes.
    jacobian_cart, jacobian_uav : sympy.Matrix
        ``J_b = d edot / d nu_b`` (6 x 6) of each body, ``edot = J_cart nu + J_uav nu_B``.
    stiffness, damping : sympy.Matrix
        Diagonals of ``K`` and ``C`` (6 each), translations then rotations.
    lever : sympy.Matrix
        The UAV's hook point seen from its centre of mass, in axes c [m].
    """

    deflection: sp.Matrix
    jacobian_cart: sp.Matrix
    jacobian_uav: sp.Matrix
    stiffness: sp.Matrix
    damping: sp.Matrix
    lever: sp.Matrix


def _uav_rotation() -> sp.Matrix:
    """``R_c/f`` of the UAV from its own angles (relative to m)."""
    return rotation_s_f(*STATE_B[3:6])


@cache
def hook() -> HookModel:
    """The hook as a spring-damper between the cradle (on the cart) and the UAV: its deflection and Jacobians."""
    r_sf, r_cf = rotation_s_f(), _uav_rotation()
    r_cradle_f = loads.rotation_c_s() * r_sf
    lever = loads.rotation_c_s() * (loads.hook_point() - loads.uav_cg())
    cradle_f = POSITION + r_sf.T * loads.hook_point()
    uav_hook_f = sp.Matrix(STATE_B[0:3]) + r_cf.T * lever
    d = r_cradle_f * (uav_hook_f - cradle_f)
    r_rel = r_cf * r_cradle_f.T
    theta = _vee(r_rel.T - r_rel) / 2
    e = sp.Matrix.vstack(d, theta).xreplace(model.base_angles())
    # edot = de/dq qdot with each body's kinematics (5.4), (5.6), linear in its speeds: J_b = de/dq_b dqdot_b/dnu_b.
    kin = model.cart_alone_model().kinematics
    kin_b = kin.xreplace(dict(zip(STATE, STATE_B, strict=True)))
    j_cart = e.jacobian(STATE[_POSE, 0]) * kin.jacobian(NU)
    j_uav = e.jacobian(STATE_B[_POSE, 0]) * kin_b.jacobian(_NU_B)
    k, c = hook_stiffness()
    return HookModel(e, j_cart, j_uav, k, c, lever)


@dataclass(frozen=True)
class HookLaw:
    """The hook's loads by virtual work, in the generic symbols ``E_SYM``, ``J_*_SYM``, ``K_SYM``, ``C_SYM``.

    Attributes
    ----------
    deflection_rate : sympy.Matrix
        ``edot = J_cart nu + J_uav nu_B`` [m/s, rad/s].
    on_cart : sympy.Matrix
        ``-J_cart^T (K e + C edot)``: the hook's wrench on the cart, in s about its pole [N, N m].
    on_uav : sympy.Matrix
        ``-J_uav^T (K e + C edot)``: the hook's wrench on the UAV, in c about its centre of mass.
    hook_wrench : sympy.Matrix
        The same on the UAV about its hook point (torque ``tau - r_h x F``), the counterpart of
        ``attachment_wrench`` of the one-body model.
    energy : sympy.Expr
        ``V = 1/2 e^T K e`` [J].
    dissipation : sympy.Expr
        ``edot^T C edot`` [W], the power the damping takes out (Rayleigh's ``2 D``).
    """

    deflection_rate: sp.Matrix
    on_cart: sp.Matrix
    on_uav: sp.Matrix
    hook_wrench: sp.Matrix
    energy: sp.Expr
    dissipation: sp.Expr


@cache
def hook_law() -> HookLaw:
    """The hook's loads from ``V = 1/2 e^T K e`` and ``D = 1/2 edot^T C edot`` by virtual work.

    The virtual work of the hook's loads on body ``b`` is ``Q_b . delta nu_b = -(K e + C edot) . J_b delta nu_b``
    (``dV = (K e) . de``, ``dD/d edot = C edot``), so ``Q_b = -J_b^T (K e + C edot)``. Written in generic
    symbols so that the export composes it with the translated geometry (a small expression graph).
    """
    e_dot = J_CART_SYM * NU + J_UAV_SYM * _NU_B
    generalised = sp.diag(*K_SYM) * E_SYM + sp.diag(*C_SYM) * e_dot
    on_cart, on_uav = -J_CART_SYM.T * generalised, -J_UAV_SYM.T * generalised
    force, torque = sp.Matrix(on_uav[0:3]), sp.Matrix(on_uav[3:6])
    about_hook = sp.Matrix.vstack(force, torque - LEVER_SYM.cross(force))
    energy = (E_SYM.T * sp.diag(*K_SYM) * E_SYM)[0] / 2
    dissipation = (e_dot.T * sp.diag(*C_SYM) * e_dot)[0]
    return HookLaw(e_dot, on_cart, on_uav, about_hook, energy, dissipation)


@dataclass(frozen=True)
class TwoBodyModel:
    """The parts of ``two_body_ode`` and ``two_body_outputs``.

    Attributes
    ----------
    cart, uav : derivation.model.BodyModel
        Each body's mass properties about its own pole, its applied wrench without the hook's (the hook's
        wrench of :func:`hook_law` is added in the export), its kinematics and (the cart) its outputs; the
        UAV's in the symbols :data:`STATE_B`.
    hook : HookModel
        The hook's geometry.
    """

    cart: model.BodyModel
    uav: model.BodyModel
    hook: HookModel


@cache
def two_body_model() -> TwoBodyModel:
    """``two_body_ode``: the cart and the UAV, each with its own momentum laws, joined by the hook.

    Inputs ``x`` (24: the cart's state, then the UAV's in the convention of ``uav_ode``), ``u = [F_motor,
    T_uav]`` (the attached pair's inputs) and ``p``.
    """
    alone, free = model.cart_alone_model(), model.uav_model()
    to_b = dict(zip(STATE, STATE_B, strict=True))
    attached = {model.DELTA_E: 0}  # the controls are neutral while the UAV is on the cart
    uav_loads = free.wrench.xreplace({**to_b, **attached})
    cart = model.BodyModel(alone.inputs, alone.mass, alone.wrench, alone.kinematics, dict(alone.outputs))
    uav = model.BodyModel([("x", list(STATE_B)), ("u", [model.T_UAV])], free.mass, uav_loads,
                          free.kinematics.xreplace(to_b))
    return TwoBodyModel(cart, uav, hook())
