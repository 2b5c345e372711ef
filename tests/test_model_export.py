"""Tests of the exported model (:mod:`derivation.export`, :mod:`derivation.model`, ``generated/``).

* The files in ``generated/`` load and equal the Functions that :func:`derivation.export.build_functions`
  builds from the current sources (same SX graphs: agreement to rounding).
* The translator's whole-model test: ``cart_ode``, ``cart_alone_ode`` and ``uav_ode`` equal a NumPy
  ``sympy.lambdify`` of :func:`derivation.model.compose` (SymPy is the independent reference).
* The Jacobians equal central finite differences of ``cart_ode``.
* Names and sizes follow the contract (:data:`catapult.contract.model.FUNCTIONS`).
* ``cart_outputs``: the hook wrench obeys Newton's and Euler's laws for the UAV, given the model's own
  accelerations.
* Reproducibility: the repository's ``generated/`` is fresh, an export into a temporary folder is
  byte-identical to it, and an edited copy is reported by ``check_generated`` and ``catapult derive --check``.

``build_functions`` takes ~10 s: one export into a temporary folder (which builds the functions once) is
shared by the whole module, and the Functions it built are kept for the in-memory comparisons.
"""

from __future__ import annotations

import json
import shutil
import zlib
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

from catapult.cli import main as cli_main
from catapult.model.parameters import (
    P_NAMES,
    CatapultConfig,
    combined_mass_properties,
    model_vector,
    p_index,
    with_values,
)
from catapult.runtime import functions as generated_functions
from derivation import export, model
from derivation.loads import param
from derivation.symbols import STATE

NP = len(P_NAMES)
P_DEFAULT = model_vector(CatapultConfig())
GENERATED = export.GENERATED_DIR
#: Build products that may sit in a working copy of generated/ without being artifacts (see .gitignore).
IGNORED_SUFFIXES = (".o", ".a", ".so", ".pyc")


@dataclass(frozen=True)
class Exported:
    """One export of the current sources into a temporary folder, and the Functions it was built from."""

    out_dir: Path
    result: export.ExportResult
    functions: dict[str, ca.Function]


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Exported:
    built: dict[str, ca.Function] = {}
    original = export.build_functions

    def capture() -> dict[str, ca.Function]:
        built.update(original())
        return built

    out_dir = tmp_path_factory.mktemp("export") / "generated"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(export, "build_functions", capture)
        result = export.export(out_dir)
    assert built, "export() did not call build_functions()"
    return Exported(out_dir, result, dict(built))


# ------------------------------------------------------------------------------------------------ helpers
def dcm_m_f(p: np.ndarray) -> np.ndarray:
    """``R_m/f`` (bank, inclination of the base) as the transpose of SciPy's intrinsic ZYX rotation."""
    bank, inclination = p[p_index("track.base_bank_rad")], p[p_index("track.base_inclination_rad")]
    return Rotation.from_euler("ZYX", [0.0, inclination, bank]).as_matrix().T


def random_p(rng: np.random.Generator) -> np.ndarray:
    """Default parameters scaled by up to +-5 %, with a tilted base, a pitched UAV mount and an offset UAV
    centre of mass (entries that are zero by default and would otherwise stay zero)."""
    p = P_DEFAULT * rng.uniform(0.95, 1.05, NP)
    p[p_index("track.base_inclination_rad")] = rng.uniform(-0.05, 0.05)
    p[p_index("track.base_bank_rad")] = rng.uniform(-0.02, 0.02)
    p[p_index("uav.mount_pitch_rad")] = rng.uniform(-0.05, 0.1)
    p[p_index("uav.cg_x_m")] = rng.uniform(-0.03, 0.03)
    return p


def random_state(rng: np.random.Generator, p: np.ndarray) -> np.ndarray:
    """A physically plausible state of the levitating cart for the parameters ``p``.

    The pole is placed in track coordinates (0-10 m along the rails, +-5 mm sideways, 37-43 mm above the
    rail plane, so every gap is 4-16 mm for the default geometry) and mapped to f with ``R_m/f^T``;
    angles within 0.02 rad (yaw 0.05), speed 0-25 m/s along the rails, small transverse and angular rates.
    """
    r_m = np.array([rng.uniform(0, 10), rng.uniform(-0.005, 0.005), rng.uniform(-0.043, -0.037)])
    angles = rng.uniform([-0.02, -0.02, -0.05], [0.02, 0.02, 0.05])
    nu = rng.uniform([0, -0.5, -0.5, -1, -1, -1], [25, 0.5, 0.5, 1, 1, 1])
    return np.concatenate([dcm_m_f(p).T @ r_m, angles, nu])


def random_mass(rng: np.random.Generator) -> np.ndarray:
    """Mass properties near those of the default cart + UAV (positive definite central inertia)."""
    return combined_mass_properties(CatapultConfig()).to_vector() * rng.uniform(0.95, 1.05, 10)


def random_input(name: str, size: int, rng: np.random.Generator, p: np.ndarray) -> np.ndarray:
    """A random value of the contract input ``name`` (``x``, ``u``, ``p``, ``nu``, ``wrench``, ``mass``)."""
    samplers = {
        "x": lambda: random_state(rng, p),
        # The two-body state: two such states (any finite state is in the smooth region of the hook).
        "x2": lambda: np.concatenate([random_state(rng, p), random_state(rng, p)]),
        "u": lambda: rng.uniform([-300.0, 0.0][:size], [400.0, 12.0][:size]),
        "p": lambda: p,
        "nu": lambda: rng.uniform(-5, 5, size),
        "wrench": lambda: rng.uniform(-500, 500, size),
        "mass": lambda: random_mass(rng),
    }
    assert name in samplers, f"no sampler for input {name!r}"
    value = np.asarray(samplers[name](), dtype=float)
    assert value.shape == (size,), (name, value.shape, size)
    return value


def dense_outputs(f: ca.Function, args: list[np.ndarray]) -> list[np.ndarray]:
    """Every output of ``f`` at ``args`` as a dense array."""
    return [np.array(ca.DM(v).full()) for v in f.call([ca.DM(a) for a in args])]


# ------------------------------------------------------------------------------ generated vs in-memory
def test_every_exported_function_is_generated(exported: Exported) -> None:
    on_disk = sorted(path.stem for path in GENERATED.glob("*.casadi"))
    assert on_disk == sorted(exported.functions) == sorted(generated_functions.FUNCTION_NAMES)


@pytest.mark.parametrize("name", generated_functions.FUNCTION_NAMES)
def test_generated_function_equals_in_memory(name: str, exported: Exported) -> None:
    loaded, built = generated_functions.load(name), exported.functions[name]
    assert loaded.name_in() == built.name_in() and loaded.name_out() == built.name_out()
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # a fixed seed per function
    for _ in range(30):
        p = random_p(rng)
        args = [random_input(built.name_in(i), built.numel_in(i), rng, p) for i in range(built.n_in())]
        for k, (got, expected) in enumerate(zip(dense_outputs(loaded, args), dense_outputs(built, args),
                                                strict=True)):
            assert np.all(np.isfinite(expected)), f"{name} output {k} not finite"
            # 1e-12: the same SX graph, serialised and read back; only the evaluation order could differ.
            np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(expected))),
                                       err_msg=f"{name}.{built.name_out(k)}")


# ------------------------------------------------------------- the translator, with SymPy as reference
BODIES = {"cart_ode": model.cart_model, "cart_alone_ode": model.cart_alone_model, "uav_ode": model.uav_model}


@pytest.mark.slow  # SymPy's lambdified model over many states
@pytest.mark.parametrize("name", list(BODIES))
def test_translator_keeps_the_sympy_model(name: str, exported: Exported) -> None:
    # What this checks is the SymPy -> CasADi translation (derivation.to_casadi) of the composed model, not
    # its physics: both sides evaluate the same model.compose(). The physics references of the exported ODEs
    # are elsewhere: the launch against kinematics and the work-energy theorem (test_simulate.py), free
    # flight against the momentum and angular-momentum laws (test_free_flight.py), the rigid body against
    # Kane's method (test_crosscheck.py).
    body = BODIES[name]()
    u_symbols = body.inputs[1][1]
    reference = sp.lambdify([list(STATE), list(u_symbols), [param(n) for n in P_NAMES]],
                            list(model.compose(body)), modules="numpy", cse=True)
    rng = np.random.default_rng(2026)
    n = 50
    ps = np.array([random_p(rng) for _ in range(n)])
    xs = np.array([random_state(rng, p) for p in ps])
    us = np.array([random_input("u", len(u_symbols), rng, P_DEFAULT) for _ in range(n)])
    expected = np.array([np.broadcast_to(v, (n,)) for v in reference(list(xs.T), list(us.T), list(ps.T))])
    got = np.array(exported.functions[name].map(n)(xs.T, us.T, ps.T))
    assert np.all(np.isfinite(expected))
    # 1e-12 relative to each state derivative's scale over the sample (~25 m/s, ~1 rad/s, ~50 m/s^2): the
    # two evaluations group the sums differently (sympy.cse vs CasADi's graph), so a component that is a
    # small difference of large terms (Wdot = g - levitation / m) carries rounding of the terms' size.
    scale = np.max(np.abs(expected), axis=1, keepdims=True)
    relative = np.abs(got - expected) / np.maximum(np.abs(expected), scale)
    assert np.max(relative) <= 1e-12, f"{name}: worst relative difference {np.max(relative):.3g}"


# ---------------------------------------------------------------------------------------- Jacobians
def _central_difference(f: ca.Function, args: list[np.ndarray], which: int) -> np.ndarray:
    """Jacobian of ``f``'s first output with respect to input ``which`` by central differences.

    Parameters
    ----------
    f : casadi.Function
        The function.
    args : list of numpy.ndarray
        The point.
    which : int
        Index of the input to differentiate by; the step is ``1e-6 max(1, |value|)`` per entry.
    """
    base = args[which]
    columns = []
    for j in range(base.size):
        h = 1e-6 * max(1.0, abs(base[j]))
        plus, minus = base.copy(), base.copy()
        plus[j] += h
        minus[j] -= h
        f_plus = np.array(f(*[plus if k == which else a for k, a in enumerate(args)])).ravel()
        f_minus = np.array(f(*[minus if k == which else a for k, a in enumerate(args)])).ravel()
        columns.append((f_plus - f_minus) / (2 * h))
    return np.column_stack(columns)


@pytest.mark.parametrize(("jac_name", "which"), [("cart_ode_jac_x", 0), ("cart_ode_jac_u", 1)])
def test_jacobian_equals_central_differences(jac_name: str, which: int, exported: Exported) -> None:
    f, jac = exported.functions["cart_ode"], exported.functions[jac_name]
    rng = np.random.default_rng(99)
    for _ in range(5):
        p = random_p(rng)
        args = [random_state(rng, p), random_input("u", 2, rng, p), p]
        analytic = np.array(ca.DM(jac(*args)).full())
        numeric = _central_difference(f, args, which)
        # 1e-6 relative to the largest entry: central differences with h = 1e-6 have truncation error
        # h^2 f''' / 6 ~ 1e-12 (h / lambda)^2 relative (lambda = 15 mm the levitation decay length) and
        # rounding error ~ eps |f| / h ~ 1e-9 relative; 1e-6 leaves margin for both.
        np.testing.assert_allclose(numeric, analytic, rtol=1e-6, atol=1e-6 * np.max(np.abs(analytic)),
                                   err_msg=jac_name)


# ---------------------------------------------------------------------------------- public contract
CONTRACT: dict[str, tuple[list[tuple[str, int]], list[tuple[str, tuple[int, int]]]]] = {
    "rigid_body_accel": ([("nu", 6), ("wrench", 6), ("mass", 10)], [("nu_dot", (6, 1))]),
    "rigid_body_ode": ([("x", 12), ("wrench", 6), ("mass", 10)], [("xdot", (12, 1))]),
    "cart_ode": ([("x", 12), ("u", 2), ("p", NP)], [("xdot", (12, 1))]),
    "cart_alone_ode": ([("x", 12), ("u", 1), ("p", NP)], [("xdot", (12, 1))]),
    "uav_ode": ([("x", 12), ("u", 2), ("p", NP)], [("xdot", (12, 1))]),
    "uav_pitch_hold": ([("x", 12), ("p", NP)], [("delta_e", (1, 1))]),
    "cart_outputs": ([("x", 12), ("u", 2), ("p", NP)], [("gaps", (4, 1)), ("attachment_wrench", (6, 1))]),
    "cart_ode_jac_x": ([("x", 12), ("u", 2), ("p", NP)], [("*", (12, 12))]),
    "cart_ode_jac_u": ([("x", 12), ("u", 2), ("p", NP)], [("*", (12, 2))]),
    "release_state": ([("x", 12), ("p", NP)], [("x_uav", (12, 1))]),
}


@pytest.mark.parametrize("name", list(CONTRACT))
def test_signature_follows_design(name: str) -> None:
    f = generated_functions.load(name)
    inputs, outputs = CONTRACT[name]
    assert [(f.name_in(i), f.numel_in(i), f.size2_in(i)) for i in range(f.n_in())] == [
        (n, size, 1) for n, size in inputs]
    # Outputs: the listed ones first, in order ("*" where the documented signatures name none); cart_outputs has more.
    assert f.n_out() >= len(outputs)
    if name != "cart_outputs":
        assert f.n_out() == len(outputs)
    for i, (out_name, shape) in enumerate(outputs):
        assert out_name in ("*", f.name_out(i)), (name, i, f.name_out(i))
        assert (f.size1_out(i), f.size2_out(i)) == shape, (name, f.name_out(i))


def test_manifest_records_the_layouts() -> None:
    # What generated/ says of itself, read back without the contract: the 12 states in the documented order,
    # the parameter names of the configuration, and every loaded Function's inputs sized by those layouts.
    layouts = generated_functions.layouts()
    assert layouts["x"].names == ("x_f", "y_f", "z_f", "phi", "theta", "psi", "U", "V", "W", "P", "Q", "R")
    assert layouts["p"].names == P_NAMES
    assert layouts["p"].units[P_NAMES.index("cart.mass_kg")] == "kg"
    assert sorted(generated_functions.manifest()["functions"]) == sorted(generated_functions.FUNCTION_NAMES)
    for name in generated_functions.FUNCTION_NAMES:
        f = generated_functions.load(name)
        for i in range(f.n_in()):
            recorded = layouts.get(f"u.{name}" if f.name_in(i) == "u" else f.name_in(i))
            if recorded is not None:
                assert f.size1_in(i) == recorded.size, (name, f.name_in(i))


# --------------------------------------------------------------------------- cart_outputs: Newton-Euler
def test_hook_wrench_obeys_newton_euler_for_the_uav(exported: Exported) -> None:
    # No air: the UAV's loads are then its weight and its thrust only, both known here without the model.
    p = model_vector(with_values(CatapultConfig(), {"environment.air_density_kgpm3": 0.0, "uav.cg_x_m": 0.04,
                                                    "uav.hook_x_m": -0.02, "track.base_inclination_rad": 0.05,
                                                    "uav.mount_pitch_rad": 0.08}))
    outputs = exported.functions["cart_outputs"]
    ode = exported.functions["cart_ode"]
    rng = np.random.default_rng(5)
    pv = {n: p[i] for i, n in enumerate(P_NAMES)}
    r_b = np.array([pv["uav.cg_x_m"], pv["uav.cg_y_m"], pv["uav.cg_z_m"]])
    hook = np.array([pv["uav.hook_x_m"], pv["uav.hook_y_m"], pv["uav.hook_z_m"]])
    m_b, g = pv["uav.mass_kg"], pv["environment.gravity_mps2"]
    r_c_s = Rotation.from_euler("y", pv["uav.mount_pitch_rad"]).as_matrix().T
    i_c = np.array([[pv["uav.inertia_xx_kgm2"], 0, -pv["uav.inertia_xz_kgm2"]], [0, pv["uav.inertia_yy_kgm2"], 0],
                    [-pv["uav.inertia_xz_kgm2"], 0, pv["uav.inertia_zz_kgm2"]]])
    i_s = r_c_s.T @ i_c @ r_c_s
    for _ in range(5):
        x = random_state(rng, p)
        u = np.array([rng.uniform(0, 300), rng.uniform(0, 12)])
        out = {outputs.name_out(k): np.array(v).ravel() for k, v in enumerate(outputs(x, u, p))}
        nu_dot = out["nu_dot"]
        np.testing.assert_allclose(nu_dot, np.array(ode(x, u, p)).ravel()[6:], rtol=1e-12, atol=1e-12)
        v, omega, v_dot, omega_dot = x[6:9], x[9:12], nu_dot[:3], nu_dot[3:]
        a_b = v_dot + np.cross(omega, v) + np.cross(omega_dot, r_b) + np.cross(omega, np.cross(omega, r_b))
        r_s_f = Rotation.from_euler("ZYX", x[5:2:-1]).as_matrix().T @ dcm_m_f(p)
        weight_s = r_s_f @ np.array([0.0, 0.0, m_b * g])
        thrust_s = r_c_s.T @ np.array([u[1], 0.0, 0.0])
        force_s = m_b * a_b - weight_s - thrust_s  # Newton for the UAV: m a = W + T + F_hook
        # Euler about the UAV's CG (weight and thrust act there): tau_hook + (hook - r_B) x F = dL/dt.
        torque_s = i_s @ omega_dot + np.cross(omega, i_s @ omega) - np.cross(hook - r_b, force_s)
        scale = m_b * max(1.0, np.max(np.abs(a_b)))
        # 1e-10 of m_B |a|: (6.3) about the cart's pole in the model versus Newton-Euler about the CG here.
        np.testing.assert_allclose(out["attachment_wrench"][:3], r_c_s @ force_s, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(out["attachment_wrench"][3:], r_c_s @ torque_s, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(out["uav_accel"], r_c_s @ a_b, rtol=0, atol=1e-12 * scale)
        assert np.all(out["gaps"] > 0)


# ---------------------------------------------------------------------------------- reproducibility
def _artifacts(folder: Path) -> dict[str, bytes]:
    """Relative path to bytes of every artifact under ``folder`` (build products excluded)."""
    return {path.relative_to(folder).as_posix(): path.read_bytes() for path in sorted(folder.rglob("*"))
            if path.is_file() and not path.name.endswith(IGNORED_SUFFIXES) and "__pycache__" not in path.parts
            and "build" not in path.relative_to(folder).parts}


def test_repository_generated_is_fresh() -> None:
    problems = export.check_generated(GENERATED)
    assert problems == [], "generated/ is stale; regenerate it with `catapult derive`:\n" + "\n".join(problems)


def test_export_is_byte_identical_to_repository(exported: Exported) -> None:
    fresh, repository = _artifacts(exported.out_dir), _artifacts(GENERATED)
    assert sorted(fresh) == sorted(repository)
    differing = [name for name in fresh if fresh[name] != repository[name]]
    assert differing == [], f"{differing} differ from generated/: run `catapult derive`"
    assert set(exported.result.files) | {"MANIFEST.json"} == set(fresh)


def test_fresh_export_passes_its_own_check(exported: Exported) -> None:
    assert export.check_generated(exported.out_dir) == []


def _flip_one_byte(path: Path) -> None:
    """Flip the lowest bit of the middle byte of ``path``."""
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("relative", ["cart_ode.casadi", "c/main.c"])
def test_check_generated_reports_an_edited_byte(relative: str, tmp_path: Path) -> None:
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED, copy)
    _flip_one_byte(copy / relative)
    problems = export.check_generated(copy)
    assert any(relative in problem and "edited" in problem for problem in problems), problems


def test_check_generated_reports_a_missing_manifest(tmp_path: Path) -> None:
    problems = export.check_generated(tmp_path)
    assert len(problems) == 1 and "MANIFEST.json" in problems[0] and "catapult derive" in problems[0]


def test_derive_check_exits_nonzero_on_a_stale_copy(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED, copy)
    _flip_one_byte(copy / "cart_ode.casadi")
    assert cli_main(["derive", "--check", "--out", str(copy)]) == 1
    assert "cart_ode.casadi" in capsys.readouterr().err


def test_load_refuses_artifacts_written_for_other_layouts(monkeypatch: pytest.MonkeyPatch) -> None:
    # A manifest whose state layout lost an entry (as an export from another contract would have) is stale.
    record = generated_functions.manifest()
    layouts = dict(record["layouts"])
    x = dict(layouts["x"])
    x["items"], x["size"] = x["items"][:-1], x["size"] - 1
    layouts["x"] = x
    monkeypatch.setattr(generated_functions, "manifest", lambda: {**record, "layouts": layouts})
    with pytest.raises(ValueError, match=r"other layouts than the contract's \(x\)"):
        generated_functions._check_layouts()


def test_c_example_start_state_is_the_rest_state(exported: Exported) -> None:
    # The derivation finds the C example's start state itself (export.rest_state). References: at rest the
    # heave, roll and pitch accelerations vanish (1e-9, the root finder's 1e-12 with margin), and the four
    # containers' field-cooled forces (levitation_fit's NumPy law, not the exported model) carry the weight of
    # cart and UAV on the level default base (1e-9 relative).
    from catapult.model import levitation_fit

    config = CatapultConfig()
    p = model_vector(config)
    x = np.array(export.rest_state(exported.functions["cart_ode"], list(p)))
    xdot = np.array(exported.functions["cart_ode"](x, np.zeros(2), p)).ravel()
    assert np.max(np.abs(xdot[7:12])) < 1e-9
    gaps = np.array(exported.functions["cart_outputs"](x, np.zeros(2), p)[0]).ravel()
    lev = config.levitation
    a_c = lev.reference_force_N * levitation_fit.container_force_scale(
        lev.discs_per_container, lev.disc_diameter_m, lev.disc_thickness_m, lev.reference_disc_diameter_m,
        lev.reference_disc_thickness_m, lev.field_factor)
    lift = float(np.sum(levitation_fit.vertical_force(gaps, a_c, lev.decay_length_m, lev.field_cooling_height_m)))
    weight = (config.cart.mass_kg + config.uav.mass_kg) * config.environment.gravity_mps2
    assert lift == pytest.approx(weight, rel=1e-9)
    main_c = (exported.out_dir / "c" / "main.c").read_text()
    assert f"{x[2]:.17g}, /* z_f */" in main_c


def test_a_stale_generated_folder_is_bad_input_at_the_command_line(monkeypatch: pytest.MonkeyPatch,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    # The documented exit codes: a stale or missing generated/ is refused before any work (exit 2) with the remedy,
    # not an internal error (exit 3 with a traceback).
    record = generated_functions.manifest()
    layouts = {**record["layouts"], "x": {**record["layouts"]["x"], "size": 11}}  # a record that does not add up
    monkeypatch.setattr(generated_functions, "manifest", lambda: {**record, "layouts": layouts})
    loaded = (generated_functions.load_library, generated_functions._load_symbolic, generated_functions._load_compiled)
    for cached in loaded:
        cached.cache_clear()
    try:
        assert cli_main(["simulate", "--json"]) == 2
        captured = capsys.readouterr()
        assert "run `catapult derive`" in captured.err and "Traceback" not in captured.err
        assert json.loads(captured.out)["exit_code"] == 2
    finally:
        monkeypatch.undo()
        for cached in loaded:
            cached.cache_clear()
