"""The two phases of the launch as CasADi functions of state, control, phase globals and ``problem_vector``.

Each :class:`Phase` is what a transcription needs and nothing more: the right-hand side, the rows of its
constraint records (:mod:`~.constraints`: the path rows evaluated at every node and interior point, the node
rows, the end rows), the variables its records bound (:class:`Box`), the integrands of the objective (the
user's terms included) and the terminal quantities. Every record's expression reads the phase's named signals
(:func:`signal_names`). Shapes (``problem_vector`` is the NLP parameter vector, :data:`~.layouts.PROBLEM_VECTOR`):

========== ===================================== ==================== ================== ==============
phase      state ``z``                           control ``control``        globals ``phase_globals``      model
========== ===================================== ==================== ================== ==============
powered    ``x`` (12) and thrust ``F`` [N] (13)  ``dF/dt`` [N/s] (1)  ``T_p``, ``a_peak`` ``cart_ode``
(two-body) ``x``, the UAV's 12, ``F`` (25)           ``dF/dt`` [N/s] (1)  ``T_p``, ``a_peak`` ``two_body_ode``
braking    ``x`` (12)                            brake ``B`` [N] (1)  ``T_b``            ``cart_alone_ode``
========== ===================================== ==================== ================== ==============

``x = [x_f, y_f, z_f, phi, theta, psi, U, V, W, P, Q, R]`` (``STATE``). The first global is the phase
duration [s]; ``a_peak`` [m/s^2] is the epigraph slack of the peak acceleration.

On the two-body model (``model="two-body"``, :data:`~.layouts.TWO_BODY_POWERED_Z`) the powered phase's state
holds the UAV's own state after the cart's, and the signals the records read are the same names with the
hook's dynamics in them: ``uav_accel_mps2`` is the UAV's own acceleration along ``x_c`` (of its centre of mass,
``dU/dt + Q W - R V`` of its state), ``hook_force_sq_N2`` the squared force of the hook's spring-damper load
(``hook_wrench`` of ``two_body_outputs``), the gaps, speed and distance the cart's.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import casadi as ca

from catapult.contract.enums import coerce
from catapult.contract.layout import Layout
from catapult.contract.model import OUTPUTS, STATE
from catapult.model.parameters import P_NAMES
from catapult.model.rail import model_parameters
from catapult.optimal_control.constraints import (
    BUILTIN_CONSTRAINTS,
    Constraint,
    ObjectiveTerm,
    Signals,
    Where,
)
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.layouts import (
    BRAKING_CONTROL,
    BRAKING_GLOBALS,
    BRAKING_Z,
    INTEGRANDS,
    POWERED_CONTROL,
    POWERED_GLOBALS,
    POWERED_Z,
    PROBLEM_VECTOR,
    TERMINAL,
    TWO_BODY_POWERED_Z,
    PhaseName,
)
from catapult.runtime.functions import load
from catapult.simulate.options import AttachmentModel

__all__ = ["Box", "Phase", "braking_phase", "powered_phase", "signal_names"]



def _model_vector(problem_vector: ca.SX, uniform_rail: bool) -> ca.SX:
    """The model parameter vector ``p`` inside ``problem_vector`` (:data:`~.layouts.PROBLEM_VECTOR`); over a uniform
    rail without the ripple's terms (:func:`catapult.model.rail.model_parameters`: the multiple-shooting stage's
    Hessian 8,347 instructions instead of 19,202, its C less than half as long)."""
    return model_parameters(problem_vector[PROBLEM_VECTOR.span(P_NAMES[0], P_NAMES[-1])], uniform_rail)


def _parameter(problem_vector: ca.SX, name: str) -> ca.SX:
    """The entry ``name`` of ``problem_vector``."""
    return problem_vector[PROBLEM_VECTOR.index(name)]


def _stack(layout: Layout, **rows: ca.SX | float) -> ca.SX:
    """The column of ``rows`` (one scalar per name of ``layout``) in the layout's order."""
    if set(rows) != set(layout.names):
        raise ValueError(f"layout {layout.name!r}: rows {sorted(rows)}, expected {list(layout.names)}")
    return ca.vertcat(*(rows[name] for name in layout.names))


def _named(outputs: dict[str, ca.SX], name: str) -> dict[str, ca.SX]:
    """The entries of the exported output ``name`` by their names (:data:`catapult.contract.model.OUTPUTS`)."""
    return OUTPUTS[name].unpack(outputs[name])


@dataclass(frozen=True)
class Box:
    """A constraint record that bounds one decision variable of a phase (``lbx``/``ubx``).

    Attributes
    ----------
    record : Constraint
        The record.
    variable : str
        The variable's name: a state of ``z`` (``"thrust_N"``), a global or the control.
    """

    record: Constraint
    variable: str


@dataclass(frozen=True)
class Phase:
    """One phase of the launch, with its constraint records and objective terms transcribed into functions.

    Attributes
    ----------
    name : PhaseName
        :attr:`PhaseName.POWERED` or :attr:`PhaseName.BRAKING`.
    states, controls, globals : tuple of str
        Names (and so sizes) of ``z``, ``control`` and ``phase_globals``; ``globals[0]`` is the duration.
    rhs : casadi.Function
        ``(z, control, problem_vector) -> dz/dt``.
    path : casadi.Function
        ``(z, phase_globals, problem_vector) -> c``, one row per entry of ``path_rows``: the rows of the
        :attr:`Where.PATH` records, at every node and interior point.
    path_rows : tuple of Constraint
        The record of each row of ``path``.
    node_path : casadi.Function
        ``(z, phase_globals, problem_vector) -> c``: the rows of the :attr:`Where.NODES` records.
    node_rows : tuple of Constraint
        The record of each row of ``node_path``.
    end : casadi.Function
        ``(z, phase_globals, problem_vector) -> c``: the rows of the :attr:`Where.END` records.
    end_rows : tuple of Constraint
        The record of each row of ``end``.
    boxes : tuple of Box
        The records that bound a variable.
    check : casadi.Function
        ``(z, phase_globals, problem_vector) -> one output per record of checks``: the expressions that
        :meth:`~.result.OptimalLaunch.verify` evaluates on the simulated states.
    checks : tuple of Constraint
        The records of ``check``'s outputs, in order: the path and node rows and the state boxes.
    integrand : casadi.Function
        ``(z, control, problem_vector) -> l``: :data:`~.layouts.INTEGRANDS` (energy rate [kW],
        ``(dF/dt / 1000)^2`` [(kN/s)^2], braking effort ``(2 B / B_max)^2`` [-], see
        :attr:`~.problem.LaunchProblem.braking_regularization`), then one row per term of ``terms``.
    terms : tuple of ObjectiveTerm
        The user's objective terms of this phase (rows 3.. of ``integrand``).
    terminal : casadi.Function
        ``(z, problem_vector) -> [speed along the rails [m/s], distance along the rails [m]]`` at the end of the phase.
    report : casadi.Function
        ``(z, control, problem_vector) -> named outputs`` for results and plots: ``track`` (4), ``gaps`` (4),
        ``accel`` (along-track acceleration of the pole [m/s^2]), ``uav_accel`` (along ``x_c`` [m/s^2]),
        ``hook_force`` (norm [N]), ``power`` (``F v`` [W]).
    signal_names : tuple of str
        The names the records' expressions may read (:func:`signal_names`).
    """

    name: PhaseName
    states: tuple[str, ...]
    controls: tuple[str, ...]
    globals: tuple[str, ...]
    rhs: ca.Function
    path: ca.Function
    path_rows: tuple[Constraint, ...]
    node_path: ca.Function
    node_rows: tuple[Constraint, ...]
    end: ca.Function
    end_rows: tuple[Constraint, ...]
    boxes: tuple[Box, ...]
    check: ca.Function
    checks: tuple[Constraint, ...]
    integrand: ca.Function
    terms: tuple[ObjectiveTerm, ...]
    terminal: ca.Function
    report: ca.Function
    signal_names: tuple[str, ...]

    @property
    def nz(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def nw(self) -> int:
        """Number of controls."""
        return len(self.controls)

    @property
    def ng(self) -> int:
        """Number of globals."""
        return len(self.globals)

    @property
    def n_integrands(self) -> int:
        """Rows of :attr:`integrand`."""
        return int(self.integrand.size1_out(0))

    @property
    def records(self) -> tuple[Constraint, ...]:
        """Every constraint record of the phase: its rows' (path, node, end) and its boxes', in that order."""
        seen: dict[int, Constraint] = {}
        for record in (*self.path_rows, *self.node_rows, *self.end_rows, *(b.record for b in self.boxes)):
            seen.setdefault(id(record), record)
        return tuple(seen.values())


_REPORT = ["track", "gaps", "accel", "uav_accel", "hook_force", "power"]


@dataclass(frozen=True)
class _Symbols:
    """The symbols of a phase and its named signals."""

    z: ca.SX
    control: ca.SX
    phase_globals: ca.SX
    problem_vector: ca.SX
    signals: Signals
    variables: dict[str, ca.SX]


def _signals(name: PhaseName, z: ca.SX, control: ca.SX, phase_globals: ca.SX, problem_vector: ca.SX,
             z_layout: Layout, control_layout: Layout, globals_layout: Layout,
             derived: dict[str, ca.SX]) -> _Symbols:
    variables = {**z_layout.unpack(z), **globals_layout.unpack(phase_globals), **control_layout.unpack(control)}
    return _Symbols(z, control, phase_globals, problem_vector, Signals(name, {**variables, **derived}), variables)


def _powered_symbols(uniform_rail: bool, model: AttachmentModel = AttachmentModel.RIGID
                     ) -> tuple[_Symbols, dict[str, ca.SX]]:
    """The powered phase's symbols on ``cart_ode`` or, on the two-body model, on ``two_body_ode`` (the cart's and
    the UAV's states; the UAV's own acceleration and the hook's dynamic load)."""
    two_body = model is AttachmentModel.TWO_BODY
    layout = TWO_BODY_POWERED_Z if two_body else POWERED_Z
    ode, out = (load(name, compiled=False) for name in (("two_body_ode", "two_body_outputs") if two_body
                                                        else ("cart_ode", "cart_outputs")))
    z, control, phase_globals, problem_vector = (
        layout.casadi_sym(ca.SX),
        POWERED_CONTROL.casadi_sym(ca.SX),
        POWERED_GLOBALS.casadi_sym(ca.SX),
        PROBLEM_VECTOR.casadi_sym(ca.SX),
    )
    x, thrust = z[layout.span("x_f", layout.names[-2])], layout.unpack(z)["thrust_N"]  # the state before F
    p = _model_vector(problem_vector, uniform_rail)
    u = ca.vertcat(thrust, _parameter(problem_vector, "launch.uav_thrust_N"))
    xdot = ode(x, u, p)
    o = out.call({out.name_in(0): x, "u": u, "p": p})
    along = _named(o, "track")
    speed, distance = along["xdot_m"], along["x_m"]
    accel = ca.jtimes(speed, x, xdot)  # along-track acceleration of the pole, d/dt of xdot_m
    if two_body:
        uav, uav_rate = x[STATE.size:], xdot[STATE.size:]
        velocity, omega = STATE.span("U", "W"), STATE.span("P", "R")
        uav_accel = (uav_rate[velocity] + ca.cross(uav[omega], uav[velocity]))[0]  # its centre of mass along x_c
        hook = o["hook_wrench"][OUTPUTS["hook_wrench"].span("X", "Z")]  # the spring-damper's force on the UAV
    else:
        uav_accel = _named(o, "uav_accel")["x"]
        hook = o["attachment_wrench"][OUTPUTS["attachment_wrench"].span("X", "Z")]  # its force part
    derived = {
        "speed_mps": speed, "distance_m": distance, "accel_mps2": accel, "gaps_m": o["gaps"],
        "gap_rates_mps": ca.jtimes(o["gaps"], x, xdot), "uav_accel_mps2": uav_accel,
        "hook_force_sq_N2": ca.sumsqr(hook), "power_W": thrust * speed,
    }
    extra = {"xdot": xdot, "track": o["track"], "hook": hook}
    return _signals(PhaseName.POWERED, z, control, phase_globals, problem_vector, layout, POWERED_CONTROL,
                    POWERED_GLOBALS, derived), extra


def _braking_symbols(uniform_rail: bool) -> tuple[_Symbols, dict[str, ca.SX]]:
    ode, out = load("cart_alone_ode", compiled=False), load("cart_alone_outputs", compiled=False)
    z, control, phase_globals, problem_vector = (
        BRAKING_Z.casadi_sym(ca.SX),
        BRAKING_CONTROL.casadi_sym(ca.SX),
        BRAKING_GLOBALS.casadi_sym(ca.SX),
        PROBLEM_VECTOR.casadi_sym(ca.SX),
    )
    p = _model_vector(problem_vector, uniform_rail)
    brake = BRAKING_CONTROL.unpack(control)["brake_force_N"]
    u = -brake
    o = out.call({"x": z, "u": u, "p": p})
    xdot = ode(z, u, p)
    along = _named(o, "track")
    speed, distance = along["xdot_m"], along["x_m"]
    derived = {"speed_mps": speed, "distance_m": distance, "accel_mps2": ca.jtimes(speed, z, xdot),
               "gaps_m": o["gaps"], "gap_rates_mps": ca.jtimes(o["gaps"], z, xdot), "power_W": -brake * speed}
    extra = {"xdot": xdot, "track": o["track"]}
    return _signals(PhaseName.BRAKING, z, control, phase_globals, problem_vector, BRAKING_Z, BRAKING_CONTROL,
                    BRAKING_GLOBALS, derived), extra


@cache
def signal_names(phase: PhaseName | str, model: AttachmentModel | str = AttachmentModel.RIGID) -> tuple[str, ...]:
    """The names of the signals a record's expression reads in ``phase``.

    The states (``x_f`` ... ``R``; ``thrust_N`` in the powered phase), the globals (``duration_s``;
    ``peak_accel_mps2``), the control (``thrust_rate_Nps`` or ``brake_force_N``: in a variable bound or an
    objective term only), and derived signals: ``speed_mps``, ``distance_m`` and ``accel_mps2`` along the rails,
    ``gaps_m`` (the four gaps, ``OUTPUTS["gaps"]`` order) and their rates ``gap_rates_mps``, ``power_W``
    (``F v``; ``-B v`` braking) and in the powered phase ``uav_accel_mps2`` (along ``x_c``) and
    ``hook_force_sq_N2`` (the squared norm of the hook force); on the two-body model the powered phase adds the
    UAV's states (``uav_x_f`` ... ``uav_R``, :data:`~.layouts.TWO_BODY_POWERED_Z`).

    Parameters
    ----------
    phase : PhaseName or str
        ``"powered"`` or ``"braking"``.
    model : AttachmentModel or str
        The powered phase's model, ``"rigid"`` or ``"two-body"``.
    """
    phase = coerce(PhaseName, phase, field="phase", error=ProblemError)
    model = coerce(AttachmentModel, model, field="model", error=ProblemError)
    symbols, _ = _powered_symbols(True, model) if phase is PhaseName.POWERED else _braking_symbols(True)
    return tuple(symbols.signals)


def _variable_of(record: Constraint, expr: ca.SX, sym: _Symbols) -> str:
    """The name of the decision variable ``expr`` is, or a ProblemError naming the record."""
    if expr.numel() == 1 and expr.is_symbolic():
        for name, variable in sym.variables.items():
            if ca.is_equal(expr, variable):
                return name
    raise ProblemError(f"constraint {record.name!r}: a bound on a control or with box = True must be one decision "
                       f"variable of the {record.phase.value} phase alone (one of {', '.join(sym.variables)})",
                       field="expression")


def _transcribe(name: PhaseName, sym: _Symbols, records: tuple[Constraint, ...]
                ) -> tuple[dict[Where, tuple[ca.SX, tuple[Constraint, ...]]], tuple[Box, ...], tuple[Constraint, ...],
                           list[ca.SX]]:
    """The rows of the phase's records by where they hold, its boxes and the expressions verify() checks."""
    rows: dict[Where, tuple[list[ca.SX], list[Constraint]]] = {w: ([], []) for w in Where}
    boxes: list[Box] = []
    checks, check_exprs = [], []
    for record in records:
        if record.phase is not name:
            continue
        expr = record.evaluate(sym.signals)
        if record.box or ca.depends_on(expr, sym.control):
            if record.signal_bound is not None:
                raise ProblemError(f"constraint {record.name!r}: a variable bound takes numeric bounds, not "
                                   f"{record.signal_bound!r}", field="expression")
            box = Box(record, _variable_of(record, expr, sym))
            boxes.append(box)
            if box.variable in TWO_BODY_POWERED_Z.names or box.variable in BRAKING_Z.names:  # every state
                checks.append(record)
                check_exprs.append(expr)
            continue
        exprs, owners = rows[record.where]
        row = record.row(sym.signals)
        if ca.depends_on(row, sym.control):
            raise ProblemError(f"constraint {record.name!r}: its bound depends on the control", field="upper")
        exprs.append(row)
        owners += [record] * int(expr.numel())
        if record.where is not Where.END:
            checks.append(record)
            check_exprs.append(expr)
    stacked = {w: (ca.vertcat(*e) if e else ca.SX(0, 1), tuple(o)) for w, (e, o) in rows.items()}
    return stacked, tuple(boxes), tuple(checks), check_exprs


def _functions(sym: _Symbols, name: PhaseName, records: tuple[Constraint, ...]) -> dict[str, Any]:
    """The phase's constraint functions built from its records (``path``, ``node_path``, ``end``, ``check``)."""
    rows, boxes, checks, check_exprs = _transcribe(name, sym, records)
    args, names = [sym.z, sym.phase_globals, sym.problem_vector], ["z", "phase_globals", "problem_vector"]

    def fn(label: str, expr: ca.SX) -> ca.Function:
        return ca.Function(f"{name.value}_{label}", args, [ca.cse(expr) if expr.numel() else expr], names, ["c"])

    check_names = [f"c{i}_{r.name}" for i, r in enumerate(checks)]
    return {
        "path": fn("path", rows[Where.PATH][0]), "path_rows": rows[Where.PATH][1],
        "node_path": fn("node_path", rows[Where.NODES][0]), "node_rows": rows[Where.NODES][1],
        "end": fn("end", rows[Where.END][0]), "end_rows": rows[Where.END][1],
        "boxes": boxes, "checks": checks,
        "check": ca.Function(f"{name.value}_check", args, check_exprs, names, check_names),
    }


def _integrand(sym: _Symbols, name: PhaseName, base: ca.SX, terms: tuple[ObjectiveTerm, ...]
               ) -> tuple[ca.Function, tuple[ObjectiveTerm, ...]]:
    own = tuple(t for t in terms if t.phase is name)
    rows = ca.vertcat(base, *(t.evaluate(sym.signals) for t in own))
    return ca.Function(f"{name.value}_integrand", [sym.z, sym.control, sym.problem_vector], [rows],
                       ["z", "control", "problem_vector"], ["l"]), own


def _phase(name: PhaseName, sym: _Symbols, records: tuple[Constraint, ...], terms: tuple[ObjectiveTerm, ...],
           base: ca.SX, zdot: ca.SX, terminal: str, report: list[Any], layouts: tuple[Layout, Layout, Layout]
           ) -> Phase:
    """A :class:`Phase` from its symbols: its records' functions, the integrands (``base`` then the user's terms),
    ``zdot``, the terminal Function (named ``terminal``) and the report's outputs (:data:`_REPORT` order)."""
    z, control, problem_vector, s = sym.z, sym.control, sym.problem_vector, sym.signals
    integrand, own = _integrand(sym, name, base, terms)
    z_layout, control_layout, globals_layout = layouts
    args, arg_names = [z, control, problem_vector], ["z", "control", "problem_vector"]
    return Phase(
        name=name,
        states=z_layout.names,
        controls=control_layout.names,
        globals=globals_layout.names,
        rhs=ca.Function(f"{name.value}_rhs", args, [zdot], arg_names, ["zdot"]),
        **_functions(sym, name, records),
        integrand=integrand,
        terms=own,
        terminal=ca.Function(terminal, [z, problem_vector],
                             [_stack(TERMINAL, speed_mps=s["speed_mps"], distance_m=s["distance_m"])],
                             ["z", "problem_vector"], ["t"]),
        report=ca.Function(f"{name.value}_report", args, report, arg_names, _REPORT),
        signal_names=tuple(s),
    )


@cache
def powered_phase(records: tuple[Constraint, ...] = BUILTIN_CONSTRAINTS,
                  terms: tuple[ObjectiveTerm, ...] = (), uniform_rail: bool = True,
                  model: AttachmentModel | str = AttachmentModel.RIGID) -> Phase:
    """The cart with the UAV attached, pushed by the motor (``cart_ode``, ``cart_outputs``; on the two-body
    model ``two_body_ode``, ``two_body_outputs``).

    Parameters
    ----------
    records : tuple of Constraint
        The constraint records (those of the powered phase are used): :data:`~.constraints.BUILTIN_CONSTRAINTS`
        and the problem's own.
    terms : tuple of ObjectiveTerm
        The user's objective terms (those of the powered phase are used).
    uniform_rail : bool
        The rails without ripple (:func:`catapult.model.rail.is_uniform`; :attr:`~.problem.LaunchProblem.uniform_rail`).
    model : AttachmentModel or str
        ``"rigid"`` (one rigid body) or ``"two-body"`` (the UAV on the compliant hook; see the module docstring).
    """
    model = coerce(AttachmentModel, model, field="model", error=ProblemError)
    sym, extra = _powered_symbols(uniform_rail, model)
    s = sym.signals
    thrust, speed, problem_vector = s["thrust_N"], s["speed_mps"], sym.problem_vector
    thrust_rate = s["thrust_rate_Nps"]
    energy_rate = (thrust * speed + _parameter(problem_vector, "motor.copper_loss_WpN2") * thrust**2) / 1e3
    base = _stack(INTEGRANDS, energy_rate_kW=energy_rate, thrust_rate_sq=(thrust_rate / 1e3) ** 2, braking_effort=0)
    report = [extra["track"], s["gaps_m"], s["accel_mps2"], s["uav_accel_mps2"], ca.norm_2(extra["hook"]),
              s["power_W"]]
    z_layout = TWO_BODY_POWERED_Z if model is AttachmentModel.TWO_BODY else POWERED_Z
    return _phase(PhaseName.POWERED, sym, records, terms, base, ca.vertcat(extra["xdot"], sym.control), "release",
                  report, (z_layout, POWERED_CONTROL, POWERED_GLOBALS))


@cache
def braking_phase(records: tuple[Constraint, ...] = BUILTIN_CONSTRAINTS,
                  terms: tuple[ObjectiveTerm, ...] = (), uniform_rail: bool = True) -> Phase:
    """The cart alone after the release, braked (``cart_alone_ode``, ``cart_alone_outputs``).

    Parameters
    ----------
    records : tuple of Constraint
        The constraint records (those of the braking phase are used).
    terms : tuple of ObjectiveTerm
        The user's objective terms (those of the braking phase are used).
    uniform_rail : bool
        The rails without ripple (see :func:`powered_phase`).
    """
    sym, extra = _braking_symbols(uniform_rail)
    s = sym.signals
    brake, problem_vector = s["brake_force_N"], sym.problem_vector
    base = _stack(INTEGRANDS, energy_rate_kW=0, thrust_rate_sq=0,
                  braking_effort=(2 * brake / _parameter(problem_vector, "motor.max_brake_force_N")) ** 2)
    report = [extra["track"], s["gaps_m"], s["accel_mps2"], 0, 0, s["power_W"]]
    return _phase(PhaseName.BRAKING, sym, records, terms, base, extra["xdot"], "stop", report,
                  (BRAKING_Z, BRAKING_CONTROL, BRAKING_GLOBALS))
