"""The catapult model assembled from the laws and the loads: the parts of every exported function.

Each function of the public contract is described by a :class:`BodyModel`: the 10 mass properties about
its pole, the applied wrench (section 7), the kinematics (5.4), (5.6), and extra outputs. The explicit
accelerations are not expanded here: the export composes ``nu_dot = M^-1 (Q - K M nu)`` of
:func:`derivation.newton_euler.nu_dot` (written in the generic symbols ``MASS``, ``WRENCH``, ``NU``) with
these parts inside CasADi, which keeps the expression graph small. :func:`compose` does the same
composition in SymPy, for references and baselines.

Inputs, in the orders of the contract (``docs/architecture.md``, Conventions):

* ``x`` (12): :data:`derivation.symbols.STATE`;
* ``u``: ``[F_motor, T_uav]`` [N] for the attached pair, ``[F_motor]`` for the cart alone,
  ``[T_uav, delta_e]`` [N, rad] for the UAV alone (propeller thrust and elevator, the control loads);
* ``p``: the flat parameter vector, one symbol per name of :data:`catapult.contract.schema.P_NAMES`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import sympy as sp

from catapult.contract import model as contract_model
from derivation import kinematics, loads, newton_euler
from derivation.frames import PHI_MF, THETA_MF, rotation_s_f, rotation_s_m
from derivation.loads import param
from derivation.symbols import MASS, NU, NU_DOT, POSITION, STATE, WRENCH

__all__ = [
    "DELTA_E",
    "F_MOTOR",
    "T_UAV",
    "BodyModel",
    "base_angles",
    "cart_alone_model",
    "cart_model",
    "compose",
    "euler_from_dcm",
    "pitch_hold",
    "release_state",
    "uav_model",
]

#: Linear-motor thrust along x_m [N] (negative when braking) and UAV propeller thrust along x_c [N].
F_MOTOR, T_UAV = sp.symbols("F_motor T_uav", real=True)
#: Elevator deflection of the UAV in free flight [rad], positive trailing edge down.
DELTA_E = sp.Symbol("delta_e", real=True)


def base_angles() -> dict[sp.Symbol, sp.Symbol]:
    """Substitution of the m/f angles of :mod:`derivation.frames` by the track parameters of ``p``."""
    return {THETA_MF: param("track.base_inclination_rad"), PHI_MF: param("track.base_bank_rad")}


@dataclass(frozen=True)
class BodyModel:
    """The parts of one rigid-body function.

    Attributes
    ----------
    inputs : list of (str, list of sympy.Symbol)
        Named inputs apart from ``p`` (``x`` and ``u``).
    mass : sympy.Matrix
        10 mass properties about the pole (in ``p``).
    wrench : sympy.Matrix
        6 applied wrench components in body axes about the pole (in ``x``, ``u``, ``p``).
    kinematics : sympy.Matrix
        ``[xdot_f, ydot_f, zdot_f, phidot, thetadot, psidot]`` (in ``x``, ``p``).
    outputs : dict of str to sympy.Matrix
        Extra named outputs; they may use :data:`NU_DOT`, the body's accelerations.
    """

    inputs: list[tuple[str, list[sp.Symbol]]]
    mass: sp.Matrix
    wrench: sp.Matrix
    kinematics: sp.Matrix
    outputs: dict[str, sp.Matrix] = field(default_factory=dict)


def _kinematics() -> sp.Matrix:
    return kinematics.state_derivative_kinematics().xreplace(base_angles())


def _sum(wrenches: list[sp.Matrix]) -> sp.Matrix:
    total = sp.zeros(6, 1)
    for w in wrenches:
        total += w
    return total


def _cart_common(mass: sp.Matrix) -> dict[str, sp.Matrix]:
    """Cart loads (7.2) and the container and track outputs shared by the attached and free cart."""
    kin = [loads.container_kinematics(i) for i in range(4)]
    lev = [loads.levitation_wrench(i) for i in range(4)]
    r_m, v_m = loads.track_coordinates()
    return {
        "gravity": loads.gravity_wrench(mass),
        "motor": loads.motor_wrench(F_MOTOR),
        "levitation": _sum(lev),
        "cart_drag": loads.cart_drag_wrench(),
        "gaps": sp.Matrix([k["gap"] for k in kin]),
        "gap_rates": sp.Matrix([k["gap_rate"] for k in kin]),
        "lateral_offsets": sp.Matrix([k["offset"] for k in kin]),
        # Force of each container pushing the cart up, normal to the rails (-z_m component) [N].
        "levitation_forces": sp.Matrix([-(rotation_s_m().T * sp.Matrix(w[0:3]))[2] for w in lev]),
        "track": sp.Matrix([r_m[0], v_m[0], r_m[2], v_m[2]]),
    }


@cache
def cart_model() -> BodyModel:
    """``cart_ode``: cart and UAV attached, one rigid body about the cart's centre of mass (section 6)."""
    mass = loads.combined_mass()
    parts = _cart_common(mass)
    uav_gravity = loads.gravity_wrench(loads.uav_mass_about_pole())
    uav_air = loads.uav_wrench(T_UAV)
    wrench = parts["gravity"] + parts["motor"] + parts["levitation"] + parts["cart_drag"] + uav_air
    outputs = {
        "gaps": parts["gaps"],
        "attachment_wrench": loads.attachment_wrench(uav_gravity + uav_air),
        "gap_rates": parts["gap_rates"],
        "lateral_offsets": parts["lateral_offsets"],
        "nu_dot": NU_DOT,
        "uav_accel": loads.uav_acceleration_c(),
        "uav_position": POSITION + rotation_s_f().T * loads.uav_cg(),
        "track": parts["track"],
        "levitation_forces": parts["levitation_forces"],
        "gravity": parts["gravity"],
        "motor": parts["motor"],
        "levitation": parts["levitation"],
        "cart_drag": parts["cart_drag"],
        "uav_loads": uav_air,
    }
    outputs = {k: v.xreplace(base_angles()) for k, v in outputs.items()}
    return BodyModel([("x", list(STATE)), ("u", [F_MOTOR, T_UAV])], mass, wrench.xreplace(base_angles()),
                     _kinematics(), outputs)


@cache
def cart_alone_model() -> BodyModel:
    """``cart_alone_ode``: the cart after release, braked by the motor (u = [F_motor])."""
    mass = loads.cart_mass()
    parts = _cart_common(mass)
    wrench = parts["gravity"] + parts["motor"] + parts["levitation"] + parts["cart_drag"]
    names = ("gaps", "gap_rates", "lateral_offsets", "track", "levitation_forces")
    outputs = {k: parts[k].xreplace(base_angles()) for k in names}
    outputs["nu_dot"] = NU_DOT
    return BodyModel([("x", list(STATE)), ("u", [F_MOTOR])], mass, wrench.xreplace(base_angles()),
                     _kinematics(), outputs)


@cache
def uav_model() -> BodyModel:
    """``uav_ode``: the UAV in free flight, pole at its centre of mass, axes c, angles relative to m."""
    mass = loads.uav_mass_about_own_cg()
    v, omega = sp.Matrix(NU[0:3]), sp.Matrix(NU[3:6])
    aero = loads.uav_aero_forces(v, omega[1], DELTA_E)
    wrench = loads.gravity_wrench(mass) + sp.Matrix.vstack(aero.force_c + sp.Matrix([T_UAV, 0, 0]),
                                                             aero.moment_c)
    outputs = {"alpha_airspeed": sp.Matrix([aero.alpha, aero.airspeed]).xreplace(base_angles())}
    return BodyModel([("x", list(STATE)), ("u", [T_UAV, DELTA_E])], mass, wrench.xreplace(base_angles()),
                     _kinematics(), outputs)


def pitch_hold() -> sp.Expr:
    """``uav_pitch_hold``: the elevator command [rad] of the UAV's pitch-attitude hold after the release.

    ``delta_e = d_max tanh((k_p (theta + theta_m/f - theta_ref) + k_q q) / d_max)``: proportional to the
    pitch above the reference attitude to the horizon (``theta`` is relative to frame m, so the base
    inclination is added; exact for zero roll and bank) and to the pitch rate ``q`` (``Q`` of the UAV's
    state), saturated smoothly at the elevator travel ``d_max = uav.max_elevator_rad``. A positive
    deflection pitches the nose down (``uav.cm_delta_e_per_rad < 0``), so positive gains restore the
    attitude. The gains are designed on the linearised ``uav_ode`` (``catapult.model.uav_control``).
    """
    theta, q = (STATE[contract_model.STATE.index(name)] for name in ("theta", "Q"))
    kp, kq, d_max = param("uav.pitch_hold_kp"), param("uav.pitch_hold_kq_s"), param("uav.max_elevator_rad")
    error = theta + THETA_MF - param("uav.pitch_hold_attitude_rad")
    return (d_max * sp.tanh((kp * error + kq * q) / d_max)).xreplace(base_angles())


def euler_from_dcm(dcm: sp.Matrix) -> sp.Matrix:
    """Roll, pitch, yaw [rad] of a direction-cosine matrix of the (5.5) sequence (pitch within +-90 deg).

    Parameters
    ----------
    dcm : sympy.Matrix
        A 3 x 3 direction-cosine matrix.
    """
    return sp.Matrix([sp.atan2(dcm[1, 2], dcm[2, 2]), -sp.asin(dcm[0, 2]), sp.atan2(dcm[0, 1], dcm[0, 0])])


@cache
def release_state() -> sp.Matrix:
    """State of the UAV at release from the state of the pair: position of its centre of mass in f,
    angles of c relative to m, velocities in c (``R_c/s (V + Omega x r_B)``, ``R_c/s Omega``)."""
    rcs, r = loads.rotation_c_s(), loads.uav_cg()
    v, omega = sp.Matrix(NU[0:3]), sp.Matrix(NU[3:6])
    pos = POSITION + rotation_s_f().T * r
    angles = euler_from_dcm(rcs * rotation_s_m())
    return sp.Matrix.vstack(pos, angles, rcs * (v + omega.cross(r)), rcs * omega).xreplace(base_angles())


def compose(body: BodyModel) -> sp.Matrix:
    """The 12 state derivatives of ``body`` as one SymPy expression (for references and baselines).

    Parameters
    ----------
    body : BodyModel
        The parts of one rigid-body function.
    """
    subs = {**dict(zip(MASS, body.mass, strict=True)), **dict(zip(WRENCH, body.wrench, strict=True))}
    return sp.Matrix.vstack(body.kinematics, newton_euler.derive().nu_dot.xreplace(subs))


