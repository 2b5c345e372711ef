"""Loads on the cart and the UAV (paper section 7, (7.1) to (7.3)), each a wrench in frame s about the pole.

The pole is the cart's centre of mass (origin of frame s, section 4). While the UAV is attached, cart and
UAV are one rigid body (section 6, "the presented equations consider both movable parts as one rigid
body"), with the combined mass properties of :func:`combined_mass` about that pole, and

    Q = Q^S + Q^B                                  (7.1, the attachment Q^SB is internal to the pair)
    Q^S = Q_g^S + Q_T^S + Q_A^S + sum_i Q_Li^S     (7.2)
    Q^B = Q_g^B + Q_T^B + Q_A^B (+ Q_delta^B = 0)  (7.3, controls neutral: their trim is in cm0)

The attachment reaction ``Q^SB`` (the wrench the hook carries) is what the UAV's own Newton–Euler
equations need in addition to ``Q^B`` to follow the cart: :func:`attachment_wrench`.

Every wrench is ``[X, Y, Z, L, M, N]`` (forces [N] in s, torques [N m] about the pole in s). Parameters are
SymPy symbols named as the entries of the flat parameter vector ``p`` (``"cart.mass_kg"``, ...; see
:func:`param` and :data:`catapult.contract.schema.P_NAMES`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from catapult.contract.model import CONTAINERS as CONTAINER_RECORDS
from catapult.contract.model import MASS as MASS_LAYOUT
from derivation import levitation
from derivation.frames import elementary, rotation_m_f, rotation_s_f, rotation_s_m
from derivation.newton_euler import bias, mass_matrix
from derivation.symbols import NU, NU_DOT, POSITION, inertia_tensor

__all__ = [
    "CONTAINERS",
    "UAV_STATE_AXES",
    "UavAero",
    "attachment_wrench",
    "cart_drag_wrench",
    "cart_mass",
    "combined_mass",
    "container_kinematics",
    "gravity_wrench",
    "levitation_wrench",
    "motor_wrench",
    "param",
    "rotation_c_s",
    "track_coordinates",
    "uav_aero_forces",
    "uav_mass_about_own_cg",
    "uav_mass_about_pole",
    "uav_wrench",
    "wrench_at",
]

#: Signs of the four containers' body coordinates (x, y), in the order of :data:`catapult.contract.model.CONTAINERS`
#: (front-left, front-right, rear-left, rear-right).
CONTAINERS: tuple[tuple[int, int], ...] = tuple((c.sign_x, c.sign_y) for c in CONTAINER_RECORDS)

#: The UAV's free-flight state uses its body axes c and its centre of mass as the pole.
UAV_STATE_AXES = "c"


@cache
def param(name: str) -> sp.Symbol:
    """The SymPy symbol of the parameter ``name`` of ``p`` (for example ``"cart.mass_kg"``)."""
    return sp.Symbol(name, real=True)


def _p(group: str, *names: str) -> list[sp.Symbol]:
    return [param(f"{group}.{n}") for n in names]


def _mass_vector(m: sp.Expr, s: sp.Matrix, inertia: sp.Matrix) -> sp.Matrix:
    """10-vector of mass properties (order of :data:`catapult.contract.model.MASS`) from mass, static moments
    and the inertia tensor (the products with the sign convention of (6.4))."""
    values = {"m": m, "S_x": s[0], "S_y": s[1], "S_z": s[2], "I_x": inertia[0, 0], "I_y": inertia[1, 1],
              "I_z": inertia[2, 2], "I_xy": -inertia[0, 1], "I_xz": -inertia[0, 2], "I_yz": -inertia[1, 2]}
    return sp.Matrix([values[n] for n in MASS_LAYOUT.names])


def _tensor(ixx: sp.Expr, iyy: sp.Expr, izz: sp.Expr, ixy: sp.Expr, ixz: sp.Expr, iyz: sp.Expr) -> sp.Matrix:
    moments = {"I_x": ixx, "I_y": iyy, "I_z": izz, "I_xy": ixy, "I_xz": ixz, "I_yz": iyz}
    return inertia_tensor(sp.Matrix([moments.get(n, 0) for n in MASS_LAYOUT.names]))


def _parallel_axis(m: sp.Expr, r: sp.Matrix) -> sp.Matrix:
    """``m (|r|^2 E - r r^T)``: the inertia of a point mass ``m`` at ``r`` about the origin [kg m^2]."""
    return m * ((r.T * r)[0] * sp.eye(3) - r * r.T)


def rotation_c_s() -> sp.Matrix:
    """``R_c/s``: UAV body axes pitched nose-up by ``uav.mount_pitch_rad`` relative to the cart."""
    return elementary(2, param("uav.mount_pitch_rad"))


def uav_cg() -> sp.Matrix:
    """UAV centre of mass in frame s, seen from the pole [m]."""
    return sp.Matrix(_p("uav", "cg_x_m", "cg_y_m", "cg_z_m"))


def hook_point() -> sp.Matrix:
    """Attachment point (origin of frame c) in frame s, seen from the pole [m]."""
    return sp.Matrix(_p("uav", "hook_x_m", "hook_y_m", "hook_z_m"))


def cart_mass() -> sp.Matrix:
    """Mass properties of the cart alone about its own centre of mass, in s (S = 0)."""
    m = param("cart.mass_kg")
    inertia = _tensor(*_p("cart", "inertia_xx_kgm2", "inertia_yy_kgm2", "inertia_zz_kgm2",
                          "inertia_xy_kgm2", "inertia_xz_kgm2", "inertia_yz_kgm2"))
    return _mass_vector(m, sp.zeros(3, 1), inertia)


def _uav_central_inertia_c() -> sp.Matrix:
    ixx, iyy, izz, ixz = _p("uav", "inertia_xx_kgm2", "inertia_yy_kgm2", "inertia_zz_kgm2", "inertia_xz_kgm2")
    return _tensor(ixx, iyy, izz, 0, ixz, 0)


def uav_mass_about_own_cg() -> sp.Matrix:
    """Mass properties of the UAV about its own centre of mass in its body axes c (free flight)."""
    return _mass_vector(param("uav.mass_kg"), sp.zeros(3, 1), _uav_central_inertia_c())


def uav_mass_about_pole() -> sp.Matrix:
    """Mass properties of the UAV about the cart's pole in axes s (parallel-axis theorem)."""
    m, r, rcs = param("uav.mass_kg"), uav_cg(), rotation_c_s()
    inertia = rcs.T * _uav_central_inertia_c() * rcs + _parallel_axis(m, r)
    return _mass_vector(m, m * r, inertia)


def combined_mass() -> sp.Matrix:
    """Mass properties of cart + UAV as one rigid body about the cart's centre of mass, in s."""
    return cart_mass() + uav_mass_about_pole()


def wrench_at(force_s: sp.Matrix, point_s: sp.Matrix, torque_s: sp.Matrix | None = None) -> sp.Matrix:
    """Wrench about the pole of a force applied at ``point_s`` (plus a pure torque), all in s.

    Parameters
    ----------
    force_s : sympy.Matrix
        The force in s [N].
    point_s : sympy.Matrix
        Where it acts, from the pole, in s [m].
    torque_s : sympy.Matrix, optional
        A pure torque in s [N m].
    """
    tau = point_s.cross(force_s)
    if torque_s is not None:
        tau = tau + torque_s
    return sp.Matrix.vstack(force_s, tau)


def gravity_wrench(mass: sp.Matrix) -> sp.Matrix:
    """``Q_g``: gravity ``[0, 0, m g]`` of frame g at the centre of mass, in s about the pole.

    The torque is ``r_c x m g = S x g_s``.

    Parameters
    ----------
    mass : sympy.Matrix
        The 10 mass properties ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole.
    """
    g_s = rotation_s_f() * sp.Matrix([0, 0, param("environment.gravity_mps2")])
    s = sp.Matrix(mass[1:4])
    return sp.Matrix.vstack(mass[0] * g_s, s.cross(g_s))


def motor_wrench(thrust: sp.Expr) -> sp.Matrix:
    """``Q_T^S``: linear-motor thrust [N] along ``x_m`` at its line of action below the centre of mass.

    Parameters
    ----------
    thrust : sympy.Expr
        Motor thrust [N].
    """
    force = rotation_s_m() * sp.Matrix([thrust, 0, 0])
    point = sp.Matrix([param("cart.motor_x_m"), 0, param("cart.motor_z_m")])
    return wrench_at(force, point)


def cart_drag_wrench() -> sp.Matrix:
    """``Q_A^S``: aerodynamic drag of the cart, ``-1/2 rho C_D A |V| V`` at the pole (no wind).

    ``|V|`` is regularised as ``sqrt(|V|^2 + eps^2)`` (``eps`` = ``uav.airspeed_regularisation_mps``) so the
    Jacobian exists at rest.
    """
    v = sp.Matrix(NU[0:3])
    eps = param("uav.airspeed_regularisation_mps")
    speed = sp.sqrt(v.dot(v) + eps**2)
    k = sp.Rational(1, 2) * param("environment.air_density_kgpm3") * param("cart.drag_area_m2")
    return sp.Matrix.vstack(-k * speed * v, sp.zeros(3, 1))


def track_coordinates() -> tuple[sp.Matrix, sp.Matrix]:
    """Position and velocity of the pole in frame m: ``(R_m/f r_f, R_m/s V)`` [m, m/s].

    Entry 0 of each is the distance and speed along the rails.
    """
    r_m = rotation_m_f() * POSITION
    v_m = rotation_s_m().T * sp.Matrix(NU[0:3])
    return r_m, v_m


def container_kinematics(i: int) -> dict[str, sp.Expr]:
    """Gap, gap rate, lateral offset and its rate of container ``i`` (0-3, order of :data:`CONTAINERS`).

    The measuring point is the container's underside, fixed in s at ``(+-cx, +-cy, cz)``; its position in
    m is ``R_m/f r_f + R_m/s r_i``, its velocity ``R_m/s (V + Omega x r_i)``. Gap ``h = -z_m`` (rail top at
    ``z_m = 0``), offset ``dy = y_m - (+-rail_half_spacing)``.

    Parameters
    ----------
    i : int
        The container, 0-3.
    """
    sx, sy = CONTAINERS[i]
    r_i = sp.Matrix([sx * param("cart.container_x_m"), sy * param("cart.container_y_m"),
                     param("cart.container_z_m")])
    r_m_s = rotation_s_m().T
    pos = rotation_m_f() * POSITION + r_m_s * r_i
    omega = sp.Matrix(NU[3:6])
    vel = r_m_s * (sp.Matrix(NU[0:3]) + omega.cross(r_i))
    rail_y = sy * param("track.rail_half_spacing_m")
    return {"point": r_i, "gap": -pos[2], "gap_rate": -vel[2], "offset": pos[1] - rail_y, "offset_rate": vel[1],
            "along": pos[0]}


def _levitation_params() -> dict[str, sp.Symbol]:
    return {name: param(f"levitation.{name}") for name in levitation.LEVITATION_PARAMETERS}


def levitation_wrench(i: int) -> sp.Matrix:
    """``Q_Li^S``: levitation load of container ``i``, a concentrated force at its measuring point (7.2).

    The force follows the container's gap, offset and their rates, and its position ``x_m`` along the rails
    (the ripple of the rails' field; its component along x_m is ``-dU/dx_m``).

    Parameters
    ----------
    i : int
        The container, 0-3.
    """
    k = container_kinematics(i)
    force_m = levitation.levitation_wrench_m(k["gap"], k["gap_rate"], k["offset"], k["offset_rate"],
                                             _levitation_params(), k["along"])
    return wrench_at(rotation_s_m() * force_m, k["point"])


@dataclass(frozen=True)
class UavAero:
    """Aerodynamic force and moment on the UAV in its body axes c at its centre of mass.

    Attributes
    ----------
    force_c : sympy.Matrix
        ``[X, 0, Z]`` [N].
    moment_c : sympy.Matrix
        ``[0, M, 0]`` [N m].
    alpha, airspeed : sympy.Expr
        Angle of attack [rad] and regularised airspeed [m/s].
    """

    force_c: sp.Matrix
    moment_c: sp.Matrix
    alpha: sp.Expr
    airspeed: sp.Expr


def uav_aero_forces(v_c: sp.Matrix, q_c: sp.Expr, delta_e: sp.Expr = sp.S.Zero) -> UavAero:
    """``Q_A^B + Q_delta^B``: lift, drag and pitching moment of the UAV from its airspeed (no wind, section 3)
    and its elevator (the control load of (7.3)).

    Parameters
    ----------
    v_c : sympy.Matrix
        Velocity of the UAV's centre of mass in its body axes ``[u, v, w]`` [m/s].
    q_c : sympy.Expr
        Pitch rate in body axes [rad/s].
    delta_e : sympy.Expr
        Elevator deflection [rad], positive trailing edge down (0, neutral, while attached to the cart).

    Notes
    -----
    ``alpha = atan2(w, sqrt(u^2 + eps^2))`` and ``V_a = sqrt(u^2 + v^2 + w^2 + eps^2)`` (in the pitch-damping
    term) are regularised by ``eps`` so that the loads and their Jacobians exist at rest; the dynamic pressure
    ``1/2 rho |v|^2`` uses the true speed, so the loads vanish at rest. Forward flight (``u > 0``) is assumed.
    ``C_L = C_L0 + C_La alpha``, ``C_D = C_D0 + k C_L^2``,
    ``C_m = C_m0 + C_ma alpha + C_mq q c / (2 V_a)``; the elevator adds ``C_Lde delta_e`` to ``C_L`` and
    ``C_mde delta_e`` to ``C_m`` (``Q_delta^B``; its drag enters through ``k C_L^2``). Lift is normal and
    drag opposite to the airspeed in the symmetry plane; side force, rolling and yawing moments are not
    modelled.
    """
    u, v, w = v_c
    eps = param("uav.airspeed_regularisation_mps")
    rho = param("environment.air_density_kgpm3")
    area, chord = param("uav.wing_area_m2"), param("uav.mean_chord_m")
    cl0, cla, cd0, kind, cm0, cma, cmq = _p("uav", "cl0", "cl_alpha_per_rad", "cd0", "induced_drag_factor",
                                           "cm0", "cm_alpha_per_rad", "cm_q_per_rad")
    airspeed = sp.sqrt(u**2 + v**2 + w**2 + eps**2)
    alpha = sp.atan2(w, sp.sqrt(u**2 + eps**2))
    # The dynamic pressure uses the true speed, so every aerodynamic load vanishes at rest.
    qbar = sp.Rational(1, 2) * rho * (u**2 + v**2 + w**2)
    cl_de, cm_de = _p("uav", "cl_delta_e_per_rad", "cm_delta_e_per_rad")
    cl = cl0 + cla * alpha + cl_de * delta_e
    cd = cd0 + kind * cl**2
    cm = cm0 + cma * alpha + cmq * q_c * chord / (2 * airspeed) + cm_de * delta_e
    ca, sa = sp.cos(alpha), sp.sin(alpha)
    force = qbar * area * sp.Matrix([-cd * ca + cl * sa, 0, -cd * sa - cl * ca])
    moment = sp.Matrix([0, qbar * area * chord * cm, 0])
    return UavAero(force, moment, alpha, airspeed)


def uav_wrench(uav_thrust: sp.Expr) -> sp.Matrix:
    """``Q^B`` without gravity: UAV aerodynamics and propeller thrust [N] along ``x_c``, in s about the pole.

    Parameters
    ----------
    uav_thrust : sympy.Expr
        UAV propeller thrust [N].
    """
    rcs, r = rotation_c_s(), uav_cg()
    v, omega = sp.Matrix(NU[0:3]), sp.Matrix(NU[3:6])
    v_c = rcs * (v + omega.cross(r))
    aero = uav_aero_forces(v_c, (rcs * omega)[1])
    force_s = rcs.T * (aero.force_c + sp.Matrix([uav_thrust, 0, 0]))
    return wrench_at(force_s, r, rcs.T * aero.moment_c)


def attachment_wrench(uav_loads_s: sp.Matrix, nu_dot: sp.Matrix = NU_DOT) -> sp.Matrix:
    """``Q^SB``: the wrench the hook applies to the UAV, in axes c about the hook point.

    The UAV, treated as a body of its own about the cart's pole (mass matrix ``M_B``), moves with the cart;
    its equations (6.3) ``M_B nu_dot + K M_B nu = Q^B + Q^SB`` give ``Q^SB`` once the pair's ``nu_dot`` is
    known. ``uav_loads_s`` is ``Q^B`` in s about the pole (gravity included).

    Parameters
    ----------
    uav_loads_s : sympy.Matrix
        The UAV's own loads (gravity, air, thrust) in s about the pole [N, N m].
    nu_dot : sympy.Matrix
        Their rates ``[Udot, ..., Rdot]`` [m/s^2, rad/s^2].
    """
    mass_b = uav_mass_about_pole()
    about_pole = mass_matrix(mass_b) * nu_dot + bias(mass_b, NU) - uav_loads_s
    force, torque = sp.Matrix(about_pole[0:3]), sp.Matrix(about_pole[3:6])
    torque_hook = torque - hook_point().cross(force)
    rcs = rotation_c_s()
    return sp.Matrix.vstack(rcs * force, rcs * torque_hook)


def uav_acceleration_c(nu_dot: sp.Matrix = NU_DOT) -> sp.Matrix:
    """Inertial acceleration of the attached UAV's centre of mass in its axes c [m/s^2].

    ``a = Vdot + Omega x V + Omegadot x r + Omega x (Omega x r)`` for the body-fixed point ``r`` of the UAV's
    centre of mass; its x component over g is the longitudinal load factor the UAV feels.
    """
    v, omega = sp.Matrix(NU[0:3]), sp.Matrix(NU[3:6])
    r = uav_cg()
    a = sp.Matrix(nu_dot[0:3]) + omega.cross(v) + sp.Matrix(nu_dot[3:6]).cross(r) + omega.cross(omega.cross(r))
    return rotation_c_s() * a


