"""What every vector of the model holds, what every quantity is called, and the exported functions.

Orders follow the paper "Mathematical model of levitating cart of magnetic UAV catapult" (section 4); they are
the conventions of ``docs/architecture.md``:

* :data:`STATE` (12): ``x = [x_f, y_f, z_f, phi, theta, psi, U, V, W, P, Q, R]``: position of the pole in
  frame f [m], quasi-Euler angles of s relative to m [rad] (roll, pitch, yaw; the rotation (5.5)), body
  velocities (5.2) [m/s] and (5.3) [rad/s];
* :data:`WRENCH` (6): ``[X, Y, Z, L, M, N]``, forces [N] then torques about the pole [N m], in frame s;
* :data:`MASS` (10): ``[m, S_x, S_y, S_z, I_x, I_y, I_z, I_xy, I_xz, I_yz]`` about the pole, S = m r_c, the
  inertia tensor ``[[I_x, -I_xy, -I_xz], [-I_xy, I_y, -I_yz], [-I_xz, -I_yz, I_z]]`` of (6.4);
* inputs: :data:`CART_INPUTS` ``u = [F_motor, T_uav]`` (attached pair), :data:`CART_ALONE_INPUTS`
  ``[F_motor]``, :data:`UAV_INPUTS` ``[T_uav, delta_e]`` (propeller thrust and elevator, the control
  loads ``Q_delta^B`` of (7.3));
* ``p``: :data:`catapult.contract.schema.P`.

:data:`FUNCTIONS` lists every exported function with its named inputs and outputs; ``derivation.export``
builds exactly these, ``MANIFEST.json`` records them, and ``catapult.runtime.functions`` loads them. Standard
library only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from catapult.contract.layout import Entry, Layout
from catapult.contract.schema import STANDARD_GRAVITY_MPS2, P

__all__ = [
    "CARTESIAN_AXES",
    "CART_ALONE_INPUTS",
    "CART_INPUTS",
    "CONTAINERS",
    "FUNCTIONS",
    "FUNCTION_NAMES",
    "MASS",
    "OUTPUTS",
    "PITCH_LIMIT_RAD",
    "REST_RESIDUALS",
    "REST_UNKNOWNS",
    "STANDARD_GRAVITY_MPS2",
    "STATE",
    "TWO_BODY_STATE",
    "UAV_INPUTS",
    "WRENCH",
    "Container",
    "Signature",
]

#: The 12-state of a rigid body.
STATE = Layout("x", [
    Entry("x_f", "m", "$x_f$ [m]", "position of the pole along x_f"),
    Entry("y_f", "m", "$y_f$ [m]", "position of the pole along y_f"),
    Entry("z_f", "m", "$z_f$ [m]", "position of the pole along z_f (down; height is -z_f)"),
    Entry("phi", "rad", r"$\phi$ [rad]", "roll of s relative to m"),
    Entry("theta", "rad", r"$\theta$ [rad]", "pitch of s relative to m"),
    Entry("psi", "rad", r"$\psi$ [rad]", "yaw of s relative to m"),
    Entry("U", "m/s", "$U$ [m/s]", "velocity of the pole along x_s (5.2)"),
    Entry("V", "m/s", "$V$ [m/s]", "velocity of the pole along y_s (5.2)"),
    Entry("W", "m/s", "$W$ [m/s]", "velocity of the pole along z_s (5.2)"),
    Entry("P", "rad/s", "$P$ [rad/s]", "angular velocity about x_s (5.3)"),
    Entry("Q", "rad/s", "$Q$ [rad/s]", "angular velocity about y_s (5.3)"),
    Entry("R", "rad/s", "$R$ [rad/s]", "angular velocity about z_s (5.3)"),
])

#: Body wrench about the pole, in frame s.
WRENCH = Layout("wrench", [
    Entry("X", "N", "$X$ [N]", "force along x_s"),
    Entry("Y", "N", "$Y$ [N]", "force along y_s"),
    Entry("Z", "N", "$Z$ [N]", "force along z_s"),
    Entry("L", "N m", "$L$ [N m]", "torque about x_s"),
    Entry("M", "N m", "$M$ [N m]", "torque about y_s"),
    Entry("N", "N m", "$N$ [N m]", "torque about z_s"),
])

#: Mass properties about the pole (6.4).
MASS = Layout("mass", [
    Entry("m", "kg", "$m$ [kg]", "mass"),
    Entry("S_x", "kg m", "$S_x$ [kg m]", "static moment m x_c"),
    Entry("S_y", "kg m", "$S_y$ [kg m]", "static moment m y_c"),
    Entry("S_z", "kg m", "$S_z$ [kg m]", "static moment m z_c"),
    Entry("I_x", "kg m^2", "$I_x$ [kg m$^2$]", "moment of inertia about x"),
    Entry("I_y", "kg m^2", "$I_y$ [kg m$^2$]", "moment of inertia about y"),
    Entry("I_z", "kg m^2", "$I_z$ [kg m$^2$]", "moment of inertia about z"),
    Entry("I_xy", "kg m^2", "$I_{xy}$ [kg m$^2$]", "product of inertia (sign of (6.4))"),
    Entry("I_xz", "kg m^2", "$I_{xz}$ [kg m$^2$]", "product of inertia (sign of (6.4))"),
    Entry("I_yz", "kg m^2", "$I_{yz}$ [kg m$^2$]", "product of inertia (sign of (6.4))"),
])

_F_MOTOR = Entry("F_motor", "N", "$F_{motor}$ [N]", "linear-motor thrust along x_m (negative when braking)")
_T_UAV = Entry("T_uav", "N", "$T_{UAV}$ [N]", "UAV propeller thrust along x_c")
#: Inputs of the attached pair (``cart_ode``, ``cart_outputs``).
CART_INPUTS = Layout("u", [_F_MOTOR, _T_UAV])
#: Inputs of the cart after release (``cart_alone_ode``, ``cart_alone_outputs``).
CART_ALONE_INPUTS = Layout("u", [_F_MOTOR])
_DELTA_E = Entry("delta_e", "rad", r"$\delta_e$ [rad]", "elevator deflection of the UAV, trailing edge down")
#: Inputs of the UAV in free flight (``uav_ode``, ``uav_outputs``).
UAV_INPUTS = Layout("u", [_T_UAV, _DELTA_E])

#: The state of the two-body model (``two_body_ode``): the cart's state (pole at its centre of mass, axes s),
#: then the UAV's in the free-flight convention of ``uav_ode`` (pole at its centre of mass, axes c, angles
#: relative to m), each the 12 of :data:`STATE` with the prefix ``cart_`` or ``uav_``.
TWO_BODY_STATE = Layout("x2", [Entry(f"{body}_{e.name}", e.unit, e.label, f"{body}: {e.doc}")
                               for body in ("cart", "uav") for e in STATE])

#: The three Cartesian axes, in order (for 3-vectors such as ``uav_accel``).
CARTESIAN_AXES: tuple[str, ...] = ("x", "y", "z")

#: Closest approach to the (5.6) singularity at pitch +-90 deg that a numeric caller may make [rad]
#: (89.9 deg): ``derivation.kinematics.check_pitch`` refuses it, the simulator stops a run that reaches it.
PITCH_LIMIT_RAD = math.radians(89.9)



@dataclass(frozen=True)
class Container:
    """One of the four liquid-nitrogen containers of the cart.

    Attributes
    ----------
    name : str
        ``"front-left"``, ``"front-right"``, ``"rear-left"`` or ``"rear-right"``.
    sign_x, sign_y : int
        Signs of its body coordinates: it sits at ``x_s = sign_x cart.container_x_m``,
        ``y_s = sign_y cart.container_y_m`` (x_s forward, y_s to the right).
    """

    name: str
    sign_x: int
    sign_y: int

    @property
    def tag(self) -> str:
        """The name as an identifier part (``"front_left"``)."""
        return self.name.replace("-", "_")


#: The containers in the order of every 4-vector (``gaps``, ``gap_rates``, ``levitation_forces``, ...).
CONTAINERS: tuple[Container, ...] = (
    Container("front-left", 1, -1), Container("front-right", 1, 1),
    Container("rear-left", -1, -1), Container("rear-right", -1, 1),
)


def _per_container(name: str, unit: str, doc: str) -> Layout:
    return Layout(name, [Entry(c.tag, unit, f"{name} {c.name} [{unit}]", doc) for c in CONTAINERS])


def _vector3(name: str, unit: str, doc: str) -> Layout:
    return Layout(name, [Entry(a, unit, f"{name} {a} [{unit}]", doc) for a in CARTESIAN_AXES])


def _wrench(name: str, doc: str) -> Layout:
    return Layout(name, [Entry(e.name, e.unit, f"{name} {e.name} [{e.unit}]", doc) for e in WRENCH])


_GAPS = _per_container("gaps", "m", "gap between the container's underside and the rail top")
_GAP_RATES = _per_container("gap_rates", "m/s", "rate of the gap")
_OFFSETS = _per_container("lateral_offsets", "m", "lateral offset of the container from its rail centre line")
_LEV_FORCES = _per_container("levitation_forces", "N", "levitation force of the container, up along -z_m")
_TRACK = Layout("track", [
    Entry("x_m", "m", "$x_m$ [m]", "position of the centre of mass along the rails"),
    Entry("xdot_m", "m/s", "$\\dot x_m$ [m/s]", "velocity along the rails"),
    Entry("z_m", "m", "$z_m$ [m]", "position of the centre of mass normal to the rails (down)"),
    Entry("zdot_m", "m/s", "$\\dot z_m$ [m/s]", "velocity normal to the rails"),
])
_NU_DOT = Layout("nu_dot", [Entry(f"{e.name}dot", f"{e.unit}/s", f"$\\dot {e.name}$ [{e.unit}/s]",
                                  f"rate of {e.name}") for e in STATE.entries_of("U", "R")])


_X2DOT_LAYOUT = Layout("x2dot", [Entry(f"{e.name}dot", f"{e.unit}/s", f"rate of {e.name}", f"rate of {e.name}")
                                  for e in TWO_BODY_STATE])
_HOOK_DEFLECTION = Layout("hook_deflection", [
    *(Entry(f"d_{a}", "m", f"$d_{a}$ [m]", f"displacement of the UAV's hook from the cradle along {a}_c")
      for a in ("x", "y", "z")),
    *(Entry(f"theta_{a}", "rad", rf"$\theta_{a}$ [rad]", f"rotation of the UAV relative to the cradle about {a}_c")
      for a in ("x", "y", "z"))])
_HOOK_DEFLECTION_RATE = Layout("hook_deflection_rate", [
    Entry(f"{e.name}dot", f"{e.unit}/s", f"rate of {e.name} [{e.unit}/s]", f"rate of {e.name}")
    for e in _HOOK_DEFLECTION])
_HOOK_POWER = Layout("hook_power", [Entry("energy", "J", "$V$ [J]", "elastic energy of the hook"),
                                    Entry("dissipation", "W", "$D$ [W]", "power taken out by the hook's damping")])
_XDOT_LAYOUT = Layout("xdot", [Entry(f"{e.name}dot", f"{e.unit}/s", f"$\\dot {e.name}$ [{e.unit}/s]",
                                      f"rate of {e.name}") for e in STATE])
_LOADS = tuple(_wrench(n, d) for n, d in (
    ("gravity", "gravity on the pair"), ("motor", "linear-motor thrust"),
    ("levitation", "sum of the four levitation wrenches"), ("cart_drag", "aerodynamic drag of the cart"),
    ("uav_loads", "aerodynamic and propeller loads of the UAV")))


#: The layouts of the named column outputs (``outputs["track"]``, ...; every output of :data:`FUNCTIONS` but
#: the Jacobians), by output name.
OUTPUTS: dict[str, Layout] = {layout.name: layout for layout in (
    _GAPS, _GAP_RATES, _OFFSETS, _LEV_FORCES, _TRACK, _NU_DOT, _XDOT_LAYOUT, *_LOADS,
    Layout("x_uav", list(STATE)), Layout("delta_e", [_DELTA_E]),
    _vector3("uav_accel", "m/s^2", "acceleration of the UAV's centre of mass, axes c"),
    _vector3("uav_position", "m", "position of the UAV's centre of mass in f"),
    _wrench("attachment_wrench", "wrench the cart exerts on the UAV at the hook"),
    _X2DOT_LAYOUT, _HOOK_DEFLECTION, _HOOK_DEFLECTION_RATE, _HOOK_POWER,
    _wrench("hook_wrench", "wrench the hook exerts on the UAV, axes c about the hook (two-body model)"),
    _wrench("hook_on_cart", "wrench the hook exerts on the cart, axes s about its centre of mass"),
    _wrench("hook_on_uav", "wrench the hook exerts on the UAV, axes c about its centre of mass"),
    _wrench("cart_applied", "loads on the cart without the hook's, axes s about its centre of mass"),
    _wrench("uav_applied", "loads on the UAV without the hook's (gravity included), axes c about its centre of mass"),
    Layout("cart_nu_dot", list(_NU_DOT)), Layout("uav_nu_dot", list(_NU_DOT)),
    Layout("alpha_airspeed", [Entry("alpha", "rad", r"$\alpha$ [rad]", "angle of attack of the UAV"),
                              Entry("airspeed", "m/s", "$V_a$ [m/s]", "airspeed of the UAV")]),
)}


@dataclass(frozen=True)
class Signature:
    """Named inputs and outputs of one exported function.

    Attributes
    ----------
    name : str
        Function name (``generated/NAME.casadi`` and the C symbol).
    inputs : tuple of Layout
        Its inputs, in order; each layout's name is the input's name.
    outputs : tuple of (str, int, int)
        Name, rows and columns of each output.
    doc : str
        One line saying what it computes.
    """

    name: str
    inputs: tuple[Layout, ...]
    outputs: tuple[tuple[str, int, int], ...]
    doc: str

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the inputs."""
        return tuple(layout.name for layout in self.inputs)

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the outputs."""
        return tuple(name for name, _, _ in self.outputs)

    def record(self) -> dict[str, list[list[object]]]:
        """``{"inputs": [[name, rows, 1]], "outputs": [[name, rows, cols]]}`` as in ``MANIFEST.json``."""
        return {"inputs": [[layout.name, layout.size, 1] for layout in self.inputs],
                "outputs": [[n, r, c] for n, r, c in self.outputs]}


def _column(layout: Layout, name: str | None = None) -> tuple[str, int, int]:
    return (layout.name if name is None else name, layout.size, 1)


_NU_LAYOUT = Layout("nu", list(STATE.entries_of("U", "R")))
_XDOT = _column(_XDOT_LAYOUT)
_LOAD_BREAKDOWN = tuple(_column(layout) for layout in _LOADS)

#: Every exported function, in alphabetical order.
FUNCTIONS: dict[str, Signature] = {s.name: s for s in sorted([
    Signature("rigid_body_accel", (_NU_LAYOUT, WRENCH, MASS), (_column(_NU_DOT),),
              "(6.3) solved for nu_dot; no forces inside"),
    Signature("rigid_body_ode", (STATE, WRENCH, MASS), (_XDOT,),
              "(5.4), (5.6) on a level base (m = f) and (6.3)"),
    Signature("cart_ode", (STATE, CART_INPUTS, P), (_XDOT,), "cart and UAV attached, one rigid body"),
    Signature("cart_ode_uniform", (STATE, CART_INPUTS, P), (_XDOT,),
              "cart_ode over uniform rails: the ripple's amplitudes of p taken as 0 and its terms left out"),
    Signature("cart_outputs", (STATE, CART_INPUTS, P), (
        *(_column(OUTPUTS[n]) for n in ("gaps", "attachment_wrench", "gap_rates", "lateral_offsets", "nu_dot",
                                        "uav_accel", "uav_position", "track", "levitation_forces")),
        *_LOAD_BREAKDOWN), "gaps, hook wrench, accelerations, loads"),
    Signature("cart_alone_ode", (STATE, CART_ALONE_INPUTS, P), (_XDOT,), "the cart after release"),
    Signature("cart_alone_outputs", (STATE, CART_ALONE_INPUTS, P), (
        _column(_GAPS), _column(_GAP_RATES), _column(_OFFSETS), _column(_TRACK), _column(_LEV_FORCES),
        _column(_NU_DOT)), "gaps and accelerations of the cart after release"),
    Signature("uav_ode", (STATE, UAV_INPUTS, P), (_XDOT,),
              "the UAV in free flight (pole at its centre of mass, axes c, angles relative to m)"),
    Signature("uav_outputs", (STATE, UAV_INPUTS, P), (_column(OUTPUTS["alpha_airspeed"]),),
              "angle of attack [rad] and airspeed [m/s] of the UAV in free flight"),
    Signature("release_state", (STATE, P), (_column(OUTPUTS["x_uav"]),),
              "the UAV's free-flight state at release from the pair's state"),
    Signature("uav_pitch_hold", (STATE, P), (_column(OUTPUTS["delta_e"]),),
              "elevator command [rad] of the UAV's pitch-attitude hold after release"),
    Signature("two_body_ode", (TWO_BODY_STATE, CART_INPUTS, P), (_column(_X2DOT_LAYOUT),),
              "cart and UAV as two bodies joined by the compliant hook"),
    Signature("two_body_outputs", (TWO_BODY_STATE, CART_INPUTS, P), tuple(_column(OUTPUTS[n]) for n in (
        "hook_wrench", "hook_deflection", "hook_deflection_rate", "hook_power", "cart_nu_dot", "uav_nu_dot",
        "hook_on_cart", "hook_on_uav", "cart_applied", "uav_applied", "gaps", "gap_rates", "lateral_offsets",
        "track", "levitation_forces")),
              "hook wrench and deflection, accelerations, loads and gaps of the two-body model"),
    Signature("cart_ode_jac_x", (STATE, CART_INPUTS, P), (("dxdot_dx", STATE.size, STATE.size),),
              "Jacobian of cart_ode with respect to x"),
    Signature("cart_ode_jac_u", (STATE, CART_INPUTS, P), (("dxdot_du", STATE.size, CART_INPUTS.size),),
              "Jacobian of cart_ode with respect to u"),
], key=lambda s: s.name)}
#: Names of the exported functions.
FUNCTION_NAMES: tuple[str, ...] = tuple(FUNCTIONS)

#: The rest state (static levitation equilibrium): the states solved for (the others are zero) ...
REST_UNKNOWNS: tuple[str, ...] = ("y_f", "z_f", "phi", "theta", "psi")
#: ... and the states whose rates (accelerations at zero velocity) must vanish there. The along-track
#: acceleration ``Udot`` is not one: on an inclined base the motor must hold the cart.
REST_RESIDUALS: tuple[str, ...] = ("V", "W", "P", "Q", "R")
