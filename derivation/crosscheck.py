"""Independent derivation of the free 6-DOF rigid body with :mod:`sympy.physics.mechanics` (Kane's method).

This module re-derives the equations of motion of section 6 without using :mod:`derivation.newton_euler`:
no momentum (6.1) or angular-momentum (6.2) law is written by hand. Instead :class:`sympy.physics.mechanics.
KanesMethod` forms Kane's equations ``M_k(q) u' = f_k(q, u)`` for

- an inertial frame ``N`` and the body frame ``B`` (frame ``s`` of the paper), oriented in ``N`` by the
  body-fixed 'ZYX' sequence yaw ``psi``, pitch ``theta``, roll ``phi`` (the sequence of (5.5));
- the coordinates ``q = [x_f, y_f, z_f, phi, theta, psi]``: the position of the pole ``O`` in ``N`` [m] and the
  three angles [rad] (``N`` plays the role of both ``f`` and ``m``: the base angles m/f are zero here);
- the generalized speeds ``u = [U, V, W, P, Q, R]``: the ``B``-components of the velocity of ``O`` [m/s] and
  of the angular velocity of ``B`` in ``N`` [rad/s], i.e. exactly ``nu`` of (6.7), so Kane's mass matrix is
  directly comparable with ``M`` of (6.4) and ``f_k`` with ``Q - K M nu`` of (6.3), (6.5), (6.8);
- the mass centre ``G`` at ``r_c = S / m`` from ``O`` in ``B`` axes;
- a :class:`~sympy.physics.mechanics.RigidBody` whose inertia is given **about the pole O** (the mass
  properties of the contract are about the pole, so no hand-written transfer is needed); sympy itself computes
  the central inertia ``I_G = I_O - m (|r_c|^2 E - r_c r_c^T)`` with
  :func:`~sympy.physics.mechanics.inertia_of_point_mass` (the parallel-axis theorem), which keeps that step
  independent of our own code;
- the loads: the force ``X b1 + Y b2 + Z b3`` applied at ``O`` and the torque ``L b1 + M b2 + N b3`` on ``B``
  (the wrench (6.8) in the contract's order), no gravity.

Vector orders and symbols are those of :mod:`derivation.symbols`: mass properties ``MASS`` (10), speeds ``NU``
(6), accelerations ``NU_DOT`` (6), wrench ``WRENCH`` (6), coordinates ``STATE[:6]``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import sympy as sp
import sympy.physics.mechanics as me

from derivation.symbols import ANGLES, MASS, NU, NU_DOT, POSITION, WRENCH

__all__ = [
    "TWO_BODY_GEOMETRY",
    "TWO_BODY_HOOK",
    "TWO_BODY_WRENCH_CART",
    "TWO_BODY_WRENCH_UAV",
    "MechanicsResult",
    "central_inertia",
    "mechanics_equations",
    "mechanics_nu_dot_numeric",
    "two_body_nu_dot_numeric",
]


@dataclass(frozen=True)
class MechanicsResult:
    """Kane's equations of the free rigid body, in the symbols of :mod:`derivation.symbols`.

    Attributes
    ----------
    mass_matrix : sympy.Matrix
        6x6 Kane mass matrix ``M_k`` in the speeds ``U..R``; comparable with ``M`` of (6.4). Polynomial in
        ``MASS`` (expanded).
    forcing : sympy.Matrix
        6x1 forcing ``f_k`` with ``M_k nu_dot = f_k``; comparable with ``Q - K M nu`` of (6.3), (6.5), (6.8).
        Polynomial in ``MASS``, ``NU`` and ``WRENCH`` (expanded).
    nu_dot : sympy.Matrix or None
        6x1 accelerations ``[Udot, Vdot, Wdot, Pdot, Qdot, Rdot]`` solved from ``M_k nu_dot = f_k`` by
        sympy's LU solve, unsimplified (a rational function of ``MASS``, ``NU``, ``WRENCH``).
    speeds : sympy.Matrix
        6x1 generalized speeds used, ``NU = [U, V, W, P, Q, R]`` (6.7).
    speed_derivatives : sympy.Matrix
        6x1 symbols standing for their time derivatives, ``NU_DOT`` (6.6).
    coordinates : sympy.Matrix
        6x1 generalized coordinates ``[x_f, y_f, z_f, phi, theta, psi]``; they enter only Kane's kinematic
        differential equations, not ``mass_matrix``, ``forcing`` or ``nu_dot``.
    """

    mass_matrix: sp.Matrix
    forcing: sp.Matrix
    nu_dot: sp.Matrix | None
    speeds: sp.Matrix
    speed_derivatives: sp.Matrix
    coordinates: sp.Matrix


@lru_cache(maxsize=1)
def _free_body() -> tuple[me.KanesMethod, me.RigidBody, dict[sp.Expr, sp.Symbol]]:
    """Build the free body and run Kane's method; return it, the body and the map dynamicsymbols -> symbols."""
    q = me.dynamicsymbols("q1:7")  # x_f, y_f, z_f, phi, theta, psi
    u = me.dynamicsymbols("u1:7")  # U, V, W, P, Q, R
    qd = [qi.diff(me.dynamicsymbols._t) for qi in q]

    frame_n = me.ReferenceFrame("N")
    frame_b = me.ReferenceFrame("B")
    # Yaw psi about n3, pitch theta about the new y, roll phi about the new x: the sequence of (5.5).
    frame_b.orient_body_fixed(frame_n, (q[5], q[4], q[3]), "ZYX")
    omega_of_qdot = frame_b.ang_vel_in(frame_n)
    # Generalized speeds are the body components of the angular velocity (5.3) ...
    frame_b.set_ang_vel(frame_n, u[3] * frame_b.x + u[4] * frame_b.y + u[5] * frame_b.z)

    origin = me.Point("N_o")
    origin.set_vel(frame_n, 0)
    pole = origin.locatenew("O", q[0] * frame_n.x + q[1] * frame_n.y + q[2] * frame_n.z)
    # ... and of the velocity of the pole (5.2).
    pole.set_vel(frame_n, u[0] * frame_b.x + u[1] * frame_b.y + u[2] * frame_b.z)

    m, s_x, s_y, s_z, i_x, i_y, i_z, i_xy, i_xz, i_yz = MASS
    centre = pole.locatenew("G", (s_x * frame_b.x + s_y * frame_b.y + s_z * frame_b.z) / m)  # r_c = S / m
    centre.v2pt_theory(pole, frame_n, frame_b)

    # sympy's inertia() takes the tensor components; the products of inertia of (6.4) enter with a minus sign.
    inertia_pole = me.inertia(frame_b, i_x, i_y, i_z, -i_xy, -i_yz, -i_xz)
    body = me.RigidBody("body", centre, frame_b, m, (inertia_pole, pole))

    x, y, z, l_, m_, n_ = WRENCH
    loads = [
        (pole, x * frame_b.x + y * frame_b.y + z * frame_b.z),  # force applied at O
        (frame_b, l_ * frame_b.x + m_ * frame_b.y + n_ * frame_b.z),  # torque on B
    ]

    # Kinematic differential equations, given to Kane already solved for q' (KanesMethod differentiates the
    # solution; a generic 6x6 solve would make that the slowest step): the velocity of O in N axes, and the
    # angle rates from the 3x3 system "B-components of the angular velocity written with q' = u".
    vel_in_n = pole.vel(frame_n).to_matrix(frame_n)
    axes = (frame_b.x, frame_b.y, frame_b.z)
    rate_matrix, rate_rhs = sp.linear_eq_to_matrix(
        [omega_of_qdot.dot(b) - u[3 + i] for i, b in enumerate(axes)], qd[3:]
    )
    angle_rates = rate_matrix.LUsolve(rate_rhs)
    kd_eqs = [qd[i] - vel_in_n[i] for i in range(3)] + [qd[3 + i] - angle_rates[i] for i in range(3)]

    kane = me.KanesMethod(frame_n, q_ind=q, u_ind=u, kd_eqs=kd_eqs)
    kane.kanes_equations([body], loads)

    names: dict[sp.Expr, sp.Symbol] = {}
    coordinates = [*POSITION, *ANGLES]
    for i in range(6):
        # Derivatives first, so that u_i(t)' is not turned into Derivative(U, t).
        names[u[i].diff(me.dynamicsymbols._t)] = NU_DOT[i]
    for i in range(6):
        names[u[i]] = NU[i]
        names[q[i]] = coordinates[i]
    return kane, body, names


def _rename(expr: sp.Matrix, names: dict[sp.Expr, sp.Symbol]) -> sp.Matrix:
    """Replace mechanics' dynamicsymbols by the symbols of :mod:`derivation.symbols`; fail if any remain."""
    renamed = expr.xreplace(names)
    left = me.find_dynamicsymbols(renamed)
    if left:
        raise RuntimeError(f"dynamicsymbols left after renaming: {sorted(map(str, left))}")
    return renamed


@lru_cache(maxsize=1)
def central_inertia() -> sp.Matrix:
    """Central inertia tensor ``I_G`` [kg m^2] in ``B`` axes, as computed by sympy's :class:`RigidBody`.

    Returns
    -------
    sympy.Matrix
        3x3, in ``MASS``; sympy obtains it from the inertia about the pole by the parallel-axis theorem.
    """
    _, body, _ = _free_body()
    return body.central_inertia.to_matrix(body.frame).applyfunc(sp.expand)


@lru_cache(maxsize=1)
def mechanics_equations() -> MechanicsResult:
    """Kane's equations of the free rigid body, the independent counterpart of (6.3)-(6.5).

    Returns
    -------
    MechanicsResult
        Mass matrix, forcing and solved accelerations in ``MASS``, ``NU``, ``WRENCH``; cached, so the
        symbolic work (about 2-3 s) is done once per process.
    """
    kane, _, names = _free_body()
    mass_matrix = _rename(kane.mass_matrix, names).applyfunc(sp.expand)
    forcing = _rename(kane.forcing, names).applyfunc(sp.expand)
    # With these speeds the dynamics do not depend on q at all (q enters only the kinematics): check it.
    coordinates = sp.Matrix([*POSITION, *ANGLES])
    if (mass_matrix.free_symbols | forcing.free_symbols) & set(coordinates):
        raise RuntimeError("Kane's mass matrix or forcing depends on the coordinates")
    nu_dot = mass_matrix.LUsolve(forcing)
    return MechanicsResult(
        mass_matrix=mass_matrix,
        forcing=forcing,
        nu_dot=nu_dot,
        speeds=NU,
        speed_derivatives=NU_DOT,
        coordinates=coordinates,
    )


@lru_cache(maxsize=1)
def _numeric_system() -> Callable[..., tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
    """Lambdify ``(mass, nu, wrench) -> (M_k, f_k)`` once."""
    result = mechanics_equations()
    args = (list(MASS), list(NU), list(WRENCH))
    return sp.lambdify(args, (result.mass_matrix, result.forcing), modules="numpy", cse=True)


def mechanics_nu_dot_numeric(
    mass: npt.ArrayLike, nu: npt.ArrayLike, wrench: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """Accelerations of the free rigid body from Kane's equations, evaluated numerically.

    Solves ``M_k nu_dot = f_k`` (the counterpart of (6.3)) with :func:`numpy.linalg.solve`; the lambdified
    ``M_k`` and ``f_k`` are cached.

    Parameters
    ----------
    mass : array_like, shape (10,)
        ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole [kg, kg m, kg m^2].
    nu : array_like, shape (6,)
        ``[U, V, W, P, Q, R]`` [m/s, rad/s].
    wrench : array_like, shape (6,)
        ``[X, Y, Z, L, M, N]`` in body axes, torque about the pole [N, N m].

    Returns
    -------
    numpy.ndarray, shape (6,)
        ``[Udot, Vdot, Wdot, Pdot, Qdot, Rdot]`` [m/s^2, rad/s^2].

    Raises
    ------
    ValueError
        If an argument has the wrong shape.
    """
    arrays = []
    for name, value, size in (("mass", mass, 10), ("nu", nu, 6), ("wrench", wrench, 6)):
        array = np.asarray(value, dtype=float)
        if array.shape != (size,):
            raise ValueError(f"{name} must have shape ({size},), got {array.shape}")
        arrays.append(array)
    mass_matrix, forcing = _numeric_system()(*arrays)
    return np.linalg.solve(np.asarray(mass_matrix, dtype=float), np.asarray(forcing, dtype=float).ravel())


# ------------------------------------------------------------------------------------ two bodies on a hook
#: Symbols of the two-body cross-derivation: each body's applied wrench in its own axes about its centre of
#: mass (``_cart``, ``_uav``), the hook's geometry and its translational stiffness and damping.
TWO_BODY_WRENCH_CART = sp.Matrix(sp.symbols("X_cart Y_cart Z_cart L_cart M_cart N_cart", real=True))
TWO_BODY_WRENCH_UAV = sp.Matrix(sp.symbols("X_uav Y_uav Z_uav L_uav M_uav N_uav", real=True))
TWO_BODY_GEOMETRY = sp.Matrix(sp.symbols("hook_x hook_y hook_z cg_x cg_y cg_z mount_pitch", real=True))
TWO_BODY_HOOK = sp.Matrix([sp.Symbol("k_t", real=True)])


@lru_cache(maxsize=1)
def _two_bodies() -> tuple[me.KanesMethod, list[sp.Expr], list[sp.Expr]]:
    """Kane's method for the cart and the UAV as two free bodies joined by a translational spring.

    Frames: ``N`` (f on a level base), ``S`` (the cart) and ``C`` (the UAV), each oriented in ``N`` by its own
    body-fixed 'ZYX' sequence; the generalized speeds are each body's ``nu`` (the contract's, so Kane's
    accelerations compare with ``two_body_ode``'s). The cradle point is fixed in ``S`` at the hook
    (``hook_*`` from the cart's centre of mass); the UAV's hook point is fixed in ``C``, at the hook seen from the
    UAV's centre of mass (``hook - cg``, turned into ``C`` by the mount pitch). The hook's force on the UAV is
    ``-k_t d`` at its hook point, with ``d`` the hook point's position from the cradle point, and the opposite
    force acts at the cradle point on the cart (Newton's third law, written as two point loads); mechanics forms
    the partial velocities, and so the moments about each centre of mass, itself.

    Only the isotropic translational spring is modelled here: as a pair of point forces along ``d`` it is exactly
    the potential ``1/2 k_t |d|^2`` of :mod:`derivation.two_body`. A damper written as such a pair,
    ``-c d'``, is not along ``d`` and so would put a net moment ``d x F`` on the pair; the Rayleigh damping of
    the derivation conserves angular momentum instead (its action and reaction are checked separately).
    """
    t = me.dynamicsymbols._t
    q = me.dynamicsymbols("q1:13")
    u = me.dynamicsymbols("u1:13")
    frame_n = me.ReferenceFrame("N")
    origin = me.Point("N_o")
    origin.set_vel(frame_n, 0)
    hx, hy, hz, gx, gy, gz, mount = TWO_BODY_GEOMETRY
    (k_t,) = TWO_BODY_HOOK
    bodies, loads, kd_eqs, centres, frames = [], [], [], [], []
    for b, (name, wrench) in enumerate((("S", TWO_BODY_WRENCH_CART), ("C", TWO_BODY_WRENCH_UAV))):
        qb, ub = q[6 * b:6 * b + 6], u[6 * b:6 * b + 6]
        frame = me.ReferenceFrame(name)
        frame.orient_body_fixed(frame_n, (qb[5], qb[4], qb[3]), "ZYX")
        omega_of_qdot = frame.ang_vel_in(frame_n)
        frame.set_ang_vel(frame_n, ub[3] * frame.x + ub[4] * frame.y + ub[5] * frame.z)
        centre = origin.locatenew(f"G_{name}", qb[0] * frame_n.x + qb[1] * frame_n.y + qb[2] * frame_n.z)
        centre.set_vel(frame_n, ub[0] * frame.x + ub[1] * frame.y + ub[2] * frame.z)
        mass = sp.Symbol(f"m_{name}", positive=True)
        ixx, iyy, izz, ixy, iyz, izx = sp.symbols(f"I_{name}_xx I_{name}_yy I_{name}_zz I_{name}_xy I_{name}_yz "
                                                  f"I_{name}_zx", real=True)
        body = me.RigidBody(f"body_{name}", centre, frame, mass,
                            (me.inertia(frame, ixx, iyy, izz, ixy, iyz, izx), centre))
        bodies.append(body)
        loads += [(centre, wrench[0] * frame.x + wrench[1] * frame.y + wrench[2] * frame.z),
                  (frame, wrench[3] * frame.x + wrench[4] * frame.y + wrench[5] * frame.z)]
        qd = [qi.diff(t) for qi in qb]
        vel_in_n = centre.vel(frame_n).to_matrix(frame_n)
        rate_matrix, rate_rhs = sp.linear_eq_to_matrix(
            [omega_of_qdot.dot(e) - ub[3 + i] for i, e in enumerate((frame.x, frame.y, frame.z))], qd[3:])
        rates = rate_matrix.LUsolve(rate_rhs)
        kd_eqs += [qd[i] - vel_in_n[i] for i in range(3)] + [qd[3 + i] - rates[i] for i in range(3)]
        centres.append(centre)
        frames.append(frame)
    (cart_cg, uav_cg), (frame_s, frame_c) = centres, frames
    cradle_frame = frame_s.orientnew("Cr", "Axis", (mount, frame_s.y))
    cradle = cart_cg.locatenew("cradle", hx * frame_s.x + hy * frame_s.y + hz * frame_s.z)
    cradle.v2pt_theory(cart_cg, frame_n, frame_s)
    # The UAV's hook point from its centre of mass: hook - cg, given in the cart's axes, in the cradle's axes;
    # fixed in C with those components (C is the cradle frame at zero deflection).
    lever = (frame_s.x * (hx - gx) + frame_s.y * (hy - gy) + frame_s.z * (hz - gz)).to_matrix(cradle_frame)
    hook_point = uav_cg.locatenew("hook", lever[0] * frame_c.x + lever[1] * frame_c.y + lever[2] * frame_c.z)
    hook_point.v2pt_theory(uav_cg, frame_n, frame_c)
    force = -k_t * hook_point.pos_from(cradle)
    loads += [(hook_point, force), (cradle, -force)]
    kane = me.KanesMethod(frame_n, q_ind=q, u_ind=u, kd_eqs=kd_eqs)
    kane.kanes_equations(bodies, loads)
    return kane, q, u


@lru_cache(maxsize=1)
def _two_body_numeric() -> tuple[Callable[..., tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]],
                                 list[sp.Symbol]]:
    """Lambdify ``(q, u, constants) -> (M_k, f_k)`` of :func:`_two_bodies` once; the constants' symbols."""
    kane, q, u = _two_bodies()
    qs, us = sp.symbols("q1:13", real=True), sp.symbols("u1:13", real=True)
    names = {**dict(zip(q, qs, strict=True)), **dict(zip(u, us, strict=True))}
    mass_matrix, forcing = (kane.mass_matrix.xreplace(names), kane.forcing.xreplace(names))
    constants = sorted((mass_matrix.free_symbols | forcing.free_symbols) - set(qs) - set(us), key=str)
    fun = sp.lambdify((list(qs), list(us), constants), (mass_matrix, forcing), modules="numpy", cse=True)
    return fun, constants


def two_body_nu_dot_numeric(x2: npt.ArrayLike, constants: dict[str, float]) -> npt.NDArray[np.float64]:
    """Accelerations of the cart and the UAV on the hook from Kane's equations, evaluated numerically.

    Parameters
    ----------
    x2 : array_like, shape (24,)
        The two-body state (the contract's ``TWO_BODY_STATE``: each body's position in f, angles, ``nu``).
    constants : dict of str to float
        Every constant by its symbol's name: ``m_S``, ``I_S_xx``, ... (inertia dyadic components about each
        centre of mass, products with sympy's sign), ``X_cart``, ..., ``N_uav`` (the applied wrenches),
        ``hook_x``, ..., ``mount_pitch`` (:data:`TWO_BODY_GEOMETRY`), ``k_t``.

    Returns
    -------
    numpy.ndarray, shape (12,)
        ``nu_dot`` of the cart, then of the UAV.

    Raises
    ------
    ValueError
        A missing constant or a state of the wrong shape.
    """
    x2 = np.asarray(x2, dtype=float)
    if x2.shape != (24,):
        raise ValueError(f"x2 must have shape (24,), got {x2.shape}")
    fun, symbols = _two_body_numeric()
    missing = sorted(str(s) for s in symbols if str(s) not in constants)
    if missing:
        raise ValueError(f"constants missing: {missing}")
    q = np.concatenate([x2[0:6], x2[12:18]])
    u = np.concatenate([x2[6:12], x2[18:24]])
    mass_matrix, forcing = fun(q, u, [constants[str(s)] for s in symbols])
    return np.linalg.solve(np.asarray(mass_matrix, dtype=float), np.asarray(forcing, dtype=float).ravel())
