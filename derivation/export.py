"""Export of the model: CasADi Functions to ``generated/NAME.casadi``, the C library, and the manifest.

``catapult derive`` calls :func:`export`. The functions and orders are the contract's (``docs/architecture.md``):

* ``rigid_body_accel(nu[6], wrench[6], mass[10]) -> nu_dot[6]``: (6.3) solved for ``nu_dot``;
* ``rigid_body_ode(x[12], wrench[6], mass[10]) -> xdot[12]``: (5.4), (5.6) with a level base (m = f);
* ``cart_ode(x[12], u[2], p) -> xdot[12]``, ``u = [F_motor, T_uav]``: cart and UAV attached;
* ``cart_alone_ode(x[12], u[1], p) -> xdot[12]``, ``u = [F_motor]``: the cart after release;
* ``uav_ode(x[12], u[2], p) -> xdot[12]``, ``u = [T_uav, delta_e]``: the UAV in free flight (its own pole
  and axes), propeller thrust [N] and elevator [rad];
* ``uav_pitch_hold(x[12], p) -> delta_e``: the elevator command of the UAV's pitch-attitude hold;
* ``cart_outputs(x[12], u[2], p)`` and ``cart_alone_outputs(x[12], u[1], p)``: gaps, attachment wrench,
  accelerations, load breakdown (names in :func:`build_functions`);
* ``release_state(x[12], p) -> x_uav[12]``: the UAV's initial state at release;
* ``cart_ode_jac_x``, ``cart_ode_jac_u``: Jacobians of ``cart_ode``;
* ``cart_ode_uniform(x[12], u[2], p) -> xdot[12]``: ``cart_ode`` over uniform rails, built with the ripple's
  amplitudes (:data:`catapult.contract.schema.RIPPLE_AMPLITUDES`) the constant 0, so that its terms drop out
  (1,279 instructions against 1,776; the value is ``cart_ode``'s with those entries of ``p`` zero).

Names, orders and signatures are the contract's (:mod:`catapult.contract.model`, :mod:`catapult.contract.schema`): the
functions built here must match :data:`catapult.contract.model.FUNCTIONS` exactly, and ``MANIFEST.json`` records
the layouts (``layouts``: ``x``, ``p``, ``wrench``, ``mass`` and the inputs ``u`` of each function) beside
the signatures, so that the artifacts describe themselves. Nothing here imports the numeric layer
``catapult``: the C example's start state (the static levitation equilibrium at the default parameters) is
found here with CasADi's Newton root finder on the exported ``cart_ode``.

Everything written is a pure function of the sources (byte-identical between runs) and is written
atomically; ``MANIFEST.json`` records the hash of every source file and of every artifact, and
:func:`check_generated` reports a stale or edited ``generated/``.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import casadi as ca
import numpy as np
import sympy as sp

from catapult.contract import model as contract_model
from catapult.contract.atomic import write_bytes_atomic, write_text_atomic
from catapult.contract.schema import P_DEFAULTS, P_NAMES, RIPPLE_AMPLITUDES, P
from catapult.contract.schema import param as schema_param
from derivation import kinematics, model, newton_euler, two_body
from derivation.codegen_c import write_c_library
from derivation.frames import PHI_MF, THETA_MF
from derivation.loads import param
from derivation.symbols import MASS, NU, NU_DOT, STATE, WRENCH
from derivation.to_casadi import translate

__all__ = ["GENERATED_DIR", "SOURCES", "ExportResult", "build_functions", "check_generated", "check_signatures",
           "export", "manifest_layouts", "rest_state", "source_stamp"]

ROOT = Path(__file__).resolve().parents[1]
GENERATED_DIR = ROOT / "generated"
#: The files whose content determines generated/ (relative to the repository root).
SOURCES: tuple[str, ...] = (
    "derivation/codegen_c.py", "derivation/export.py", "derivation/frames.py", "derivation/kinematics.py",
    "derivation/levitation.py", "derivation/loads.py", "derivation/model.py", "derivation/newton_euler.py",
    "derivation/symbols.py", "derivation/templates/CMakeLists.txt.in", "derivation/templates/Makefile.in",
    "derivation/templates/main.c.in", "derivation/to_casadi.py", "derivation/two_body.py",
    "catapult/contract/__init__.py", "catapult/contract/layout.py", "catapult/contract/model.py",
    "catapult/contract/schema.py",
)
X_NAMES = list(contract_model.STATE.names)
_NU = contract_model.STATE.span("U", "R")
#: Thrust of the C example's launch [N]: the paper's 2 g (19.6 m/s^2) on a 6 kg pair, rounded to 0.1 N.
_EXAMPLE_THRUST_N = float(np.round(6.0 * 19.6, 1))


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def source_hashes(root: Path = ROOT) -> dict[str, str]:
    """SHA-256 of every file of :data:`SOURCES` (line ends normalised)."""
    return {rel: _sha256((root / rel).read_bytes().replace(b"\r\n", b"\n")) for rel in SOURCES}


def source_stamp(hashes: dict[str, str] | None = None) -> str:
    """One hash over all sources and the CasADi version: the stamp of every generated file.

    Parameters
    ----------
    hashes : dict of str to str, optional
        Source hashes (:func:`source_hashes` when omitted).
    """
    hashes = source_hashes() if hashes is None else hashes
    text = "\n".join(f"{k} {v}" for k, v in sorted(hashes.items())) + f"\ncasadi {ca.__version__}\n"
    return _sha256(text.encode())


def _p_symbols() -> list[sp.Symbol]:
    return [param(n) for n in P_NAMES]


def _check_symbols(name: str, exprs: list[sp.Matrix], allowed: set[sp.Symbol]) -> None:
    free: set[sp.Basic] = set()
    for e in exprs:
        free |= e.free_symbols
    unknown = sorted(str(s) for s in free - allowed)
    if unknown:
        raise ValueError(f"{name}: symbols {unknown} are neither inputs nor parameters "
                         "(catapult.contract.schema.P_NAMES)")


@cache
def _rigid_body_accel() -> ca.Function:
    """``rigid_body_accel(nu, wrench, mass) -> nu_dot``: (6.3) solved for ``nu_dot``, translated once."""
    nu, wrench, mass = ca.SX.sym("nu", 6), ca.SX.sym("wrench", 6), ca.SX.sym("mass", 10)
    mapping = {**dict(zip(NU, ca.vertsplit(nu), strict=True)),
               **dict(zip(WRENCH, ca.vertsplit(wrench), strict=True)),
               **dict(zip(MASS, ca.vertsplit(mass), strict=True))}
    nu_dot = ca.vertcat(*translate(newton_euler.derive().nu_dot, mapping))
    return ca.Function("rigid_body_accel", [nu, wrench, mass], [nu_dot], ["nu", "wrench", "mass"], ["nu_dot"])


def _rigid_body(nu_sx: ca.SX, wrench_sx: ca.SX, mass_sx: ca.SX) -> ca.SX:
    """``nu_dot`` of (6.3) composed (inlined) from SX values of nu, the wrench and the mass properties."""
    return _rigid_body_accel()(nu_sx, wrench_sx, mass_sx)


def _body_function(name: str, body: model.BodyModel, p_sx: ca.SX, p_syms: list[sp.Symbol],
                   outputs_name: str | None) -> list[ca.Function]:
    ins = [ca.SX.sym(n, len(syms)) for n, syms in body.inputs]
    mapping = dict(zip(p_syms, ca.vertsplit(p_sx), strict=True))
    for sx, (_, syms) in zip(ins, body.inputs, strict=True):
        mapping.update(zip(syms, ca.vertsplit(sx), strict=True))
    allowed = set(mapping)
    _check_symbols(name, [body.mass, body.wrench, body.kinematics], allowed)
    mass_sx = ca.vertcat(*translate(body.mass, mapping))
    wrench_sx = ca.vertcat(*translate(body.wrench, mapping))
    kin_sx = ca.vertcat(*translate(body.kinematics, mapping))
    x_sx = ins[0]
    nu_dot_sx = _rigid_body(x_sx[_NU], wrench_sx, mass_sx)
    xdot = ca.vertcat(kin_sx, nu_dot_sx)
    in_names = [n for n, _ in body.inputs] + ["p"]
    out = [ca.Function(name, [*ins, p_sx], [xdot], in_names, ["xdot"])]
    if outputs_name is not None:
        mapping.update(zip(NU_DOT, ca.vertsplit(nu_dot_sx), strict=True))
        _check_symbols(outputs_name, list(body.outputs.values()), allowed | set(NU_DOT))
        names = list(body.outputs)
        flat = translate(sp.Matrix.vstack(*[body.outputs[k] for k in names]), mapping)
        values, k = [], 0
        for n in names:
            size = body.outputs[n].rows
            values.append(ca.vertcat(*flat[k:k + size]))
            k += size
        out.append(ca.Function(outputs_name, [*ins, p_sx], values, in_names, names))
    return out


@cache
def _hook_law() -> ca.Function:
    """The hook's loads of :func:`derivation.two_body.hook_law` in its generic symbols, translated once."""
    law = two_body.hook_law()
    args = {"e": two_body.E_SYM, "j_cart": two_body.J_CART_SYM, "j_uav": two_body.J_UAV_SYM, "nu": NU,
            "nu_b": sp.Matrix(two_body.STATE_B[_NU, 0]), "k": two_body.K_SYM, "c": two_body.C_SYM,
            "lever": two_body.LEVER_SYM}
    sx = {n: ca.SX.sym(n, len(v)) for n, v in args.items()}
    mapping = {sym: value for n, v in args.items() for sym, value in zip(v, ca.vertsplit(sx[n]), strict=True)}
    outs = {"deflection_rate": law.deflection_rate, "on_cart": law.on_cart, "on_uav": law.on_uav,
            "hook_wrench": law.hook_wrench, "power": sp.Matrix([law.energy, law.dissipation])}
    values = [ca.vertcat(*translate(v, mapping)) for v in outs.values()]
    return ca.Function("hook_law", list(sx.values()), values, list(sx), list(outs))


def _two_body_functions(p_sx: ca.SX, p_syms: list[sp.Symbol]) -> tuple[ca.Function, ca.Function]:
    """``two_body_ode`` and ``two_body_outputs``: each body's (6.3) about its own pole, joined by the hook."""
    tb = two_body.two_body_model()
    x2 = ca.SX.sym("x2", contract_model.TWO_BODY_STATE.size)
    u = ca.SX.sym("u", contract_model.CART_INPUTS.size)
    n = contract_model.STATE.size
    x_cart, x_uav = x2[:n], x2[n:]
    mapping = {**dict(zip(p_syms, ca.vertsplit(p_sx), strict=True)),
               **dict(zip(STATE, ca.vertsplit(x_cart), strict=True)),
               **dict(zip(two_body.STATE_B, ca.vertsplit(x_uav), strict=True)),
               **dict(zip([model.F_MOTOR, model.T_UAV], ca.vertsplit(u), strict=True))}
    h = tb.hook
    parts = [tb.cart.mass, tb.cart.wrench, tb.cart.kinematics, tb.uav.mass, tb.uav.wrench, tb.uav.kinematics,
             h.deflection, h.jacobian_cart, h.jacobian_uav, h.stiffness, h.damping, h.lever]
    _check_symbols("two_body_ode", parts, set(mapping))
    sizes = [part.rows * part.cols for part in parts]
    flat = translate(sp.Matrix.vstack(*[part.reshape(part.rows * part.cols, 1) for part in parts]), mapping)
    values, k = [], 0
    for size in sizes:
        values.append(ca.vertcat(*flat[k:k + size]))
        k += size
    mass_c, loads_c, kin_c, mass_u, loads_u, kin_u, e, j_cart, j_uav, stiff, damp, lever = values
    e_dot, on_cart, on_uav, hook_wrench, power = _hook_law()(e, j_cart, j_uav, x_cart[_NU], x_uav[_NU], stiff,
                                                             damp, lever)
    nu_dot_c = _rigid_body(x_cart[_NU], loads_c + on_cart, mass_c)
    nu_dot_u = _rigid_body(x_uav[_NU], loads_u + on_uav, mass_u)
    x2dot = ca.vertcat(kin_c, nu_dot_c, kin_u, nu_dot_u)
    names = ["x2", "u", "p"]
    ode = ca.Function("two_body_ode", [x2, u, p_sx], [x2dot], names, ["x2dot"])
    outs = {"hook_wrench": hook_wrench, "hook_deflection": e, "hook_deflection_rate": e_dot, "hook_power": power,
            "cart_nu_dot": nu_dot_c, "uav_nu_dot": nu_dot_u, "hook_on_cart": on_cart, "hook_on_uav": on_uav,
            "cart_applied": loads_c, "uav_applied": loads_u}
    # The cart's gaps and track coordinates, as the cart alone has them.
    extra = ["gaps", "gap_rates", "lateral_offsets", "track", "levitation_forces"]
    _check_symbols("two_body_outputs", [tb.cart.outputs[k] for k in extra], set(mapping))
    flat = translate(sp.Matrix.vstack(*[tb.cart.outputs[k] for k in extra]), mapping)
    k = 0
    for name in extra:
        size = tb.cart.outputs[name].rows
        outs[name] = ca.vertcat(*flat[k:k + size])
        k += size
    outputs = ca.Function("two_body_outputs", [x2, u, p_sx], list(outs.values()), names, list(outs))
    return ode, outputs


def build_functions() -> dict[str, ca.Function]:
    """Build every exported CasADi Function from the derivation (no files written)."""
    p_syms = _p_symbols()
    p_sx = ca.SX.sym("p", len(p_syms))
    wrench, mass = ca.SX.sym("wrench", contract_model.WRENCH.size), ca.SX.sym("mass", contract_model.MASS.size)
    fns = {"rigid_body_accel": _rigid_body_accel()}
    x = ca.SX.sym("x", contract_model.STATE.size)
    # No p here: the rigid body's angles are taken relative to a level base (m = f).
    kin = kinematics.state_derivative_kinematics().xreplace({THETA_MF: 0, PHI_MF: 0})
    kin_sx = ca.vertcat(*translate(kin, dict(zip(STATE, ca.vertsplit(x), strict=True))))
    fns["rigid_body_ode"] = ca.Function("rigid_body_ode", [x, wrench, mass],
                                        [ca.vertcat(kin_sx, _rigid_body(x[_NU], wrench, mass))],
                                        ["x", "wrench", "mass"], ["xdot"])
    cart_ode, cart_outputs = _body_function("cart_ode", model.cart_model(), p_sx, p_syms, "cart_outputs")
    fns["cart_ode"], fns["cart_outputs"] = cart_ode, cart_outputs
    alone, alone_out = _body_function("cart_alone_ode", model.cart_alone_model(), p_sx, p_syms,
                                      "cart_alone_outputs")
    fns["cart_alone_ode"], fns["cart_alone_outputs"] = alone, alone_out
    (fns["uav_ode"], fns["uav_outputs"]) = _body_function("uav_ode", model.uav_model(), p_sx, p_syms, "uav_outputs")
    mapping = {**dict(zip(p_syms, ca.vertsplit(p_sx), strict=True)), **dict(zip(STATE, ca.vertsplit(x), strict=True))}
    rel = model.release_state()
    _check_symbols("release_state", [rel], set(mapping))
    fns["release_state"] = ca.Function("release_state", [x, p_sx], [ca.vertcat(*translate(rel, mapping))],
                                       ["x", "p"], ["x_uav"])
    hold = model.pitch_hold()
    _check_symbols("uav_pitch_hold", [sp.Matrix([hold])], set(mapping))
    delta_e = ca.vertcat(*translate(sp.Matrix([hold]), mapping))
    fns["uav_pitch_hold"] = ca.Function("uav_pitch_hold", [x, p_sx], [delta_e], ["x", "p"], ["delta_e"])
    fns["two_body_ode"], fns["two_body_outputs"] = _two_body_functions(p_sx, p_syms)
    xs, us = ca.SX.sym("x", contract_model.STATE.size), ca.SX.sym("u", contract_model.CART_INPUTS.size)
    xdot = cart_ode(xs, us, p_sx)
    fns["cart_ode_jac_x"] = ca.Function("cart_ode_jac_x", [xs, us, p_sx], [ca.jacobian(xdot, xs)],
                                        ["x", "u", "p"], ["dxdot_dx"])
    fns["cart_ode_jac_u"] = ca.Function("cart_ode_jac_u", [xs, us, p_sx], [ca.jacobian(xdot, us)],
                                        ["x", "u", "p"], ["dxdot_du"])
    p_uniform = ca.vertcat(*(0 if name in RIPPLE_AMPLITUDES else p_sx[k] for k, name in enumerate(P_NAMES)))
    fns["cart_ode_uniform"] = ca.Function("cart_ode_uniform", [xs, us, p_sx], [cart_ode(xs, us, p_uniform)],
                                          ["x", "u", "p"], ["xdot"])
    return fns


def _signature(f: ca.Function) -> dict[str, list[list[object]]]:
    return {"inputs": [[f.name_in(i), f.size1_in(i), f.size2_in(i)] for i in range(f.n_in())],
            "outputs": [[f.name_out(i), f.size1_out(i), f.size2_out(i)] for i in range(f.n_out())]}


def check_signatures(fns: dict[str, ca.Function]) -> None:
    """Raise ``ValueError`` unless ``fns`` are exactly the contract's functions with its signatures.

    Parameters
    ----------
    fns : dict of str to casadi.Function
        What :func:`build_functions` returns.
    """
    if sorted(fns) != sorted(contract_model.FUNCTIONS):
        raise ValueError(f"exported functions {sorted(fns)}: expected those of catapult.contract.model.FUNCTIONS, "
                         f"{sorted(contract_model.FUNCTIONS)}")
    for name, f in fns.items():
        expected = contract_model.FUNCTIONS[name].record()
        if _signature(f) != expected:
            raise ValueError(f"{name}: signature {_signature(f)}: expected {expected} "
                             "(catapult.contract.model.FUNCTIONS)")


def manifest_layouts() -> dict[str, dict]:
    """The layouts ``MANIFEST.json`` records: ``x``, ``p``, ``wrench``, ``mass`` and ``u`` of each function."""
    layouts = {"x": contract_model.STATE, "p": P, "wrench": contract_model.WRENCH, "mass": contract_model.MASS}
    for name, sig in contract_model.FUNCTIONS.items():
        for layout in sig.inputs:
            if layout.name == "u":
                layouts[f"u.{name}"] = layout
    return {k: v.to_dict() for k, v in sorted(layouts.items())}


def rest_state(cart_ode: ca.Function, p: list[float], *, z_guess: float = -0.04, tol: float = 1e-12) -> list[float]:
    """The static levitation equilibrium of ``cart_ode`` at rest with ``u = 0`` (the C example's start state).

    The states :data:`catapult.contract.model.REST_UNKNOWNS` are solved for with CasADi's Newton root finder so that
    the rates of :data:`catapult.contract.model.REST_RESIDUALS` vanish at zero velocity; the other states are zero.

    Parameters
    ----------
    cart_ode : casadi.Function
        ``cart_ode(x, u, p)`` as built by :func:`build_functions`.
    p : list of float
        Parameter vector (:data:`catapult.contract.schema.P` order).
    z_guess : float
        Starting height of the pole [m] (negative: above the rails, z is down).
    tol : float
        Tolerance on the residual accelerations [m/s^2, rad/s^2].

    Raises
    ------
    RuntimeError
        When the residual stays above ``1e3 tol`` (the levitation cannot carry the weight near the guess).
    """
    state = contract_model.STATE
    unknowns = [state.index(n) for n in contract_model.REST_UNKNOWNS]
    residuals = [state.index(n) for n in contract_model.REST_RESIDUALS]
    n_u = cart_ode.size1_in(1)
    y, up = ca.SX.sym("y", len(unknowns)), ca.SX.sym("up", n_u + cart_ode.size1_in(2))
    x = ca.SX.zeros(state.size)
    for k, i in enumerate(unknowns):
        x[i] = y[k]
    xdot = cart_ode(x, up[:n_u], up[n_u:])
    g = ca.Function("residuals", [y, up], [ca.vertcat(*[xdot[i] for i in residuals])])
    solver = ca.rootfinder("equilibrium", "newton", g, {"abstol": tol, "max_iter": 100, "error_on_fail": False})
    guess = [z_guess if n == "z_f" else 0.0 for n in contract_model.REST_UNKNOWNS]
    args = ca.vertcat(ca.DM.zeros(n_u), ca.DM(p))
    sol = [float(v) for v in ca.vertsplit(solver(ca.DM(guess), args))]
    residual = float(ca.mmax(ca.fabs(g(ca.DM(sol), args))))
    if not residual <= 1e3 * tol:
        raise RuntimeError(f"static equilibrium of the default cart not found: residual acceleration {residual:.3g}")
    out = [0.0] * state.size
    for k, i in enumerate(unknowns):
        out[i] = sol[k]
    return out


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export` wrote.

    Attributes
    ----------
    out_dir : pathlib.Path
        The folder.
    stamp : str
        Hash of the sources.
    files : dict of str to str
        Relative path to SHA-256 of every artifact.
    changed : list of str
        Files whose content changed in this run.
    """

    out_dir: Path
    stamp: str
    files: dict[str, str]
    changed: list[str]


def export(out_dir: Path = GENERATED_DIR) -> ExportResult:
    """Build the functions and write ``out_dir``: ``NAME.casadi``, ``c/``, ``MANIFEST.json``.

    Parameters
    ----------
    out_dir : pathlib.Path
        The folder (created when missing).
    """
    hashes = source_hashes()
    stamp = source_stamp(hashes)
    fns = build_functions()
    check_signatures(fns)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    old_manifest = out_dir / "MANIFEST.json"
    previous = json.loads(old_manifest.read_text()).get("files", {}) if old_manifest.is_file() else {}
    files: dict[str, str] = {}
    changed: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in sorted(fns):
            tmp_file = Path(tmp) / f"{name}.casadi"
            fns[name].save(str(tmp_file))
            data = tmp_file.read_bytes()
            files[f"{name}.casadi"] = _sha256(data)
            if write_bytes_atomic(out_dir / f"{name}.casadi", data):
                changed.append(f"{name}.casadi")
    p_default = list(P_DEFAULTS)
    x_init = rest_state(fns["cart_ode"], p_default)
    c_dir = out_dir / "c"
    # The motor pushes and brakes up to motor.max_force_N (the simulator's clip, catapult.simulate.thrust).
    max_force = float(schema_param("motor.max_force_N").default)
    written = write_c_library([fns[n] for n in sorted(fns)], c_dir, signatures=contract_model.FUNCTIONS,
                              output_layouts=contract_model.OUTPUTS, p_default=p_default, stamp=stamp,
                              motor_force_range=(-max_force, max_force), uav_max_thrust="uav.max_thrust_N",
                              x_init={n: float(v) for n, v in zip(X_NAMES, x_init, strict=True) if v != 0.0},
                              motor_thrust=_EXAMPLE_THRUST_N)
    for path in written:
        rel = path.relative_to(out_dir).as_posix()
        files[rel] = _sha256(path.read_bytes())
        if previous.get(rel) != files[rel]:
            changed.append(rel)
    manifest = {
        "generator": "catapult derive",
        "stamp": stamp,
        "versions": {"casadi": ca.__version__, "sympy": sp.__version__},
        "sources": hashes,
        "layouts": manifest_layouts(),
        "functions": {n: _signature(fns[n]) for n in sorted(fns)},
        "files": dict(sorted(files.items())),
    }
    if write_text_atomic(out_dir / "MANIFEST.json", json.dumps(manifest, indent=1, sort_keys=True) + "\n"):
        changed.append("MANIFEST.json")
    return ExportResult(out_dir, stamp, files, changed)


def check_generated(out_dir: Path = GENERATED_DIR) -> list[str]:
    """Problems that make ``out_dir`` stale: changed sources, edited, missing or unlisted artifacts.

    Returns an empty list when ``out_dir`` is exactly what :func:`export` would write.

    Parameters
    ----------
    out_dir : pathlib.Path
        The artifacts' folder.
    """
    out_dir = Path(out_dir)
    fix = "run `catapult derive`" + ("" if out_dir.resolve() == GENERATED_DIR.resolve() else f" --out {out_dir}")
    manifest_path = out_dir / "MANIFEST.json"
    if not manifest_path.is_file():
        return [f"{manifest_path} is missing: {fix}"]
    manifest = json.loads(manifest_path.read_text())
    problems = []
    now = source_hashes()
    for rel, digest in sorted(now.items()):
        if manifest.get("sources", {}).get(rel) != digest:
            problems.append(f"{rel} changed since {out_dir} was written: {fix}")
    if manifest.get("stamp") != source_stamp(now):
        problems.append(f"the source stamp differs (sources or CasADi version): {fix}")
    listed = manifest.get("files", {})
    for rel, digest in sorted(listed.items()):
        path = out_dir / rel
        if not path.is_file():
            problems.append(f"{path} is missing: {fix}")
        elif _sha256(path.read_bytes()) != digest:
            problems.append(f"{path} was edited (its hash differs from MANIFEST.json): {fix}")
    artifacts = {p.relative_to(out_dir).as_posix() for p in out_dir.rglob("*")
                 if p.is_file() and p.suffix in {".casadi", ".c", ".h"} | ({""} if p.name == "Makefile" else set())}
    for rel in sorted(artifacts - set(listed)):
        problems.append(f"{out_dir / rel} is not listed in MANIFEST.json (left over or added by hand): remove it")
    if manifest.get("layouts") != manifest_layouts():
        problems.append("the layouts in MANIFEST.json differ from the contract's (catapult.contract.model, "
                        f"catapult.contract.schema): {fix}")
    return problems
