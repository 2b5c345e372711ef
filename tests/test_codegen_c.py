"""Tests of :mod:`derivation.codegen_c`: the generated C library compiles clean, agrees with CasADi, runs.

The functions exported here are stand-ins with the contract's names (``rigid_body_accel``,
``rigid_body_ode``, ``cart_ode``, ``cart_alone_ode``, ``uav_ode``, ``cart_outputs`` and the two Jacobians) and
signatures made here from the contract's layouts, built of sin/cos/tan/exp/sqrt/atan2/if_else, SX functions
called from MX ones, a linear solve and sparse Jacobians, so that the generated code uses work arrays, calls
between functions and sparse outputs as the real model's does. The C folder is written and compiled once per
module.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from memcheck import build_sanitized, run_sanitized, run_valgrind

from catapult.contract.layout import Entry, Layout
from catapult.contract.model import CART_ALONE_INPUTS, CART_INPUTS, MASS, OUTPUTS, STATE, WRENCH, Signature
from derivation.codegen_c import (
    STRICT_CFLAGS,
    _renamed,
    build_shared_library,
    c_macro_name,
    load_external,
    void_unused_parameters,
    write_c_library,
)

PREFIX = "catapult"
STAMP = "3f9a6c0e1d2b4a5968778695a4b3c2d1e0f1a2b3c4d5e6f708192a3b4c5d6e7f"
X_NAMES = ["x_f", "y_f", "z_f", "phi", "theta", "psi", "U", "V", "W", "P", "Q", "R"]
#: ~30 named parameters; the last five are values whose decimal text is hard to round-trip.
P_SPEC: tuple[tuple[str, float], ...] = (
    ("cart.mass_kg", 12.5),
    ("cart.S_x_kgm", 0.0),
    ("cart.S_y_kgm", 0.0),
    ("cart.S_z_kgm", 0.0),
    ("cart.I_x_kgm2", 0.9),
    ("cart.I_y_kgm2", 1.4),
    ("cart.I_z_kgm2", 1.7),
    ("cart.I_xy_kgm2", 0.01),
    ("cart.I_xz_kgm2", -0.02),
    ("cart.I_yz_kgm2", 0.005),
    ("uav.mass_kg", 4.0),
    ("uav.I_x_kgm2", 0.2),
    ("uav.I_y_kgm2", 0.3),
    ("uav.I_z_kgm2", 0.45),
    ("levitation.force0_N", 300.0),
    ("levitation.decay_length_m", 0.012),
    ("levitation.gap0_m", 0.02),
    ("levitation.damping_Ns_m", 60.0),
    ("guidance.stiffness_N_m", 4000.0),
    ("guidance.damping_Ns_m", 40.0),
    ("attitude.damping_Nms_rad", 5.0),
    ("attitude.yaw_stiffness_Nm_rad", 200.0),
    ("drag.cd_area_m2", 0.05),
    ("air.density_kg_m3", 1.225),
    ("gravity.g_m_s2", 9.80665),
    ("brake.start_m", 25.0),
    ("brake.gain_Ns_m", 80.0),
    ("hook.z_m", 0.15),
    ("motor.efficiency", 0.1),
    ("uav.max_thrust_N", 12.0),
    ("test.one_third", 1.0 / 3.0),
    ("test.smallest_normal", 2.2250738585072014e-308),
    ("test.avogadro", 6.02214076e23),
    ("test.negative_zero", -0.0),
)
P_NAMES = [name for name, _ in P_SPEC]
P_DEFAULT = [value for _, value in P_SPEC]
NP = len(P_NAMES)
X_INIT = {"z_f": 0.002, "phi": 0.01, "theta": -0.005, "U": 0.5}
MOTOR_THRUST = 150.0
#: The stand-in motor's thrust range [N] (the example refuses a thrust outside it).
MOTOR_RANGE = (-250.0, 300.0)
TIMEOUT_S = 120.0
FILES = ["CMakeLists.txt", "Makefile", "catapult_model.c", "catapult_model.h", "catapult_params.h", "main.c"]
HEAP_CALL = re.compile(r"\b(malloc|calloc|realloc|free)\s*\(")


# --------------------------------------------------------------------------------------- stand-in model
def _p(p: ca.MX, name: str) -> ca.MX:
    return p[P_NAMES.index(name)]


def make_functions() -> list[ca.Function]:
    """The stand-in functions, with the contract's names and signatures."""
    nu, wrench, mass = ca.SX.sym("nu", 6), ca.SX.sym("wrench", 6), ca.SX.sym("mass", 10)
    m, sx, sy, sz, ix, iy, iz, ixy, ixz, iyz = ca.vertsplit(mass)
    inertia = ca.vertcat(ca.horzcat(ix, -ixy, -ixz), ca.horzcat(-ixy, iy, -iyz), ca.horzcat(-ixz, -iyz, iz))
    v, w = nu[:3], nu[3:]
    force = wrench[:3] - m * ca.cross(w, v) + ca.cross(w, ca.cross(w, ca.vertcat(sx, sy, sz)))
    torque = wrench[3:] - ca.cross(w, ca.mtimes(inertia, w))
    accel = ca.vertcat(force / m, ca.solve(inertia, torque))
    rigid_body_accel = ca.Function(
        "rigid_body_accel", [nu, wrench, mass], [accel], ["nu", "wrench", "mass"], ["nu_dot"]
    )

    x = ca.SX.sym("x", 12)
    phi, theta, psi = x[3], x[4], x[5]
    cph, sph, cth, sth, cps, sps = ca.cos(phi), ca.sin(phi), ca.cos(theta), ca.sin(theta), ca.cos(psi), ca.sin(psi)
    rot = ca.vertcat(
        ca.horzcat(cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps),
        ca.horzcat(cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps),
        ca.horzcat(-sth, sph * cth, cph * cth),
    )
    p_, q_, r_ = x[9], x[10], x[11]
    angle_rates = ca.vertcat(
        p_ + ca.tan(theta) * (q_ * sph + r_ * cph), q_ * cph - r_ * sph, (q_ * sph + r_ * cph) / cth
    )
    xdot = ca.vertcat(ca.mtimes(rot, x[6:9]), angle_rates, rigid_body_accel(x[6:], wrench, mass))
    rigid_body_ode = ca.Function("rigid_body_ode", [x, wrench, mass], [xdot], ["x", "wrench", "mass"], ["xdot"])

    X, P = ca.MX.sym("x", 12), ca.MX.sym("p", NP)
    U2, U1 = ca.MX.sym("u", 2), ca.MX.sym("u", 1)
    g = _p(P, "gravity.g_m_s2")
    corner = ((0.2, 0.3), (-0.2, 0.3), (0.2, -0.3), (-0.2, -0.3))
    gaps = ca.vertcat(*[_p(P, "levitation.gap0_m") - X[2] - a * X[3] + b * X[4] for a, b in corner])
    lev = _p(P, "levitation.force0_N") * ca.exp(-gaps / _p(P, "levitation.decay_length_m"))
    speed = ca.sqrt(X[6] ** 2 + X[7] ** 2 + X[8] ** 2 + 1e-6)
    drag = 0.5 * _p(P, "air.density_kg_m3") * _p(P, "drag.cd_area_m2") * X[6] * speed
    brake = ca.if_else(X[0] > _p(P, "brake.start_m"), -_p(P, "brake.gain_Ns_m") * X[6], 0)
    m_cart = _p(P, "cart.mass_kg")
    m_uav = _p(P, "uav.mass_kg")
    cart_mass = P[0:10]
    with_uav = ca.vertcat(m_cart + m_uav, P[1:4], P[4:7] + P[11:14], P[7:10])

    def cart_wrench(thrust: ca.MX, uav_thrust: ca.MX, m_total: ca.MX) -> ca.MX:
        side = _p(P, "test.one_third") * ca.atan2(X[7], 1 + X[6] ** 2 + _p(P, "test.avogadro") * 1e-24)
        return ca.vertcat(
            (1 + _p(P, "motor.efficiency")) * thrust + uav_thrust - drag + brake - m_total * g * ca.sin(X[4]),
            -_p(P, "guidance.stiffness_N_m") * X[1] - _p(P, "guidance.damping_Ns_m") * X[7] + side,
            m_total * g * ca.cos(X[4]) * ca.cos(X[3]) - ca.sum1(lev) - _p(P, "levitation.damping_Ns_m") * X[8],
            -0.2 * (lev[0] - lev[1] + lev[2] - lev[3]) - _p(P, "attitude.damping_Nms_rad") * X[9],
            0.3 * (lev[0] + lev[1] - lev[2] - lev[3])
            - _p(P, "attitude.damping_Nms_rad") * X[10]
            - _p(P, "hook.z_m") * uav_thrust,
            -_p(P, "attitude.yaw_stiffness_Nm_rad") * X[5]
            - _p(P, "attitude.damping_Nms_rad") * X[11]
            + _p(P, "test.smallest_normal")
            + _p(P, "test.negative_zero"),
        )

    wrench_attached = cart_wrench(U2[0], U2[1], m_cart + m_uav)
    xdot_attached = rigid_body_ode(X, wrench_attached, with_uav)
    io = (["x", "u", "p"], ["xdot"])
    cart_ode = ca.Function("cart_ode", [X, U2, P], [xdot_attached], *io)
    cart_alone_ode = ca.Function(
        "cart_alone_ode", [X, U1, P], [rigid_body_ode(X, cart_wrench(U1[0], 0, m_cart), cart_mass)], *io
    )
    uav_mass = ca.vertcat(m_uav, 0, 0, 0, P[11:14], 0, 0, 0)
    uav_wrench = ca.vertcat(U1[0] - m_uav * g * ca.sin(X[4]) - drag, 0, m_uav * g * ca.cos(X[4]), 0, 0, 0)
    uav_ode = ca.Function("uav_ode", [X, U1, P], [rigid_body_ode(X, uav_wrench, uav_mass)], *io)
    attachment = ca.vertcat(U2[1], 0, m_uav * g, 0, _p(P, "hook.z_m") * U2[1], 0)
    cart_outputs = ca.Function(
        "cart_outputs",
        [X, U2, P],
        [gaps, attachment, xdot_attached[6:], lev],
        ["x", "u", "p"],
        ["gaps", "attachment_wrench", "accel", "levitation_force"],
    )
    cart_ode_jac_x = ca.Function(
        "cart_ode_jac_x", [X, U2, P], [ca.jacobian(xdot_attached, X)], ["x", "u", "p"], ["jac_xdot_x"]
    )
    cart_ode_jac_u = ca.Function(
        "cart_ode_jac_u", [X, U2, P], [ca.jacobian(xdot_attached, U2)], ["x", "u", "p"], ["jac_xdot_u"]
    )
    return [
        rigid_body_accel,
        rigid_body_ode,
        cart_ode,
        cart_alone_ode,
        uav_ode,
        cart_outputs,
        cart_ode_jac_x,
        cart_ode_jac_u,
    ]


#: Layouts of the stand-ins' inputs: the contract's, with a parameter vector of its own.
P_LAYOUT = Layout("p", [Entry(name, "-", doc=f"stand-in parameter {name}") for name in P_NAMES])
INPUT_LAYOUTS = {"x": STATE, "p": P_LAYOUT, "wrench": WRENCH, "mass": MASS,
                 "nu": Layout("nu", STATE.entries_of("U", "R"))}
U_LAYOUTS = {"cart_ode": CART_INPUTS, "cart_outputs": CART_INPUTS, "cart_ode_jac_x": CART_INPUTS,
             "cart_ode_jac_u": CART_INPUTS, "cart_alone_ode": CART_ALONE_INPUTS,
             "uav_ode": Layout("u", [CART_INPUTS.item("T_uav")])}
#: Layouts of the stand-ins' column outputs: the contract's, two of them under the stand-ins' own names.
OUTPUT_LAYOUTS = {**OUTPUTS, "accel": Layout("accel", OUTPUTS["nu_dot"].items),
                  "levitation_force": Layout("levitation_force", OUTPUTS["levitation_forces"].items)}


def signatures(functions: list[ca.Function], inputs: dict[str, Layout] | None = None) -> dict[str, Signature]:
    """The stand-ins' signatures: their inputs' layouts (``inputs`` overrides some) and outputs."""
    layouts = {**INPUT_LAYOUTS, **(inputs or {})}
    return {f.name(): Signature(f.name(),
                                tuple(U_LAYOUTS[f.name()] if n == "u" else layouts[n] for n in f.name_in()),
                                tuple((f.name_out(i), f.size1_out(i), f.size2_out(i)) for i in range(f.n_out())),
                                f"stand-in {f.name()}") for f in functions}


def library_arguments(functions: list[ca.Function]) -> dict:
    """The keywords of :func:`write_c_library` for the stand-ins."""
    return {"signatures": signatures(functions), "output_layouts": OUTPUT_LAYOUTS, "p_default": P_DEFAULT,
            "stamp": STAMP, "motor_force_range": MOTOR_RANGE, "uav_max_thrust": "uav.max_thrust_N"}


def write_library(out_dir: Path, functions: list[ca.Function] | None = None) -> list[Path]:
    """Write the stand-in library into ``out_dir`` (also used by the cross-process determinism test)."""
    functions = make_functions() if functions is None else functions
    return write_c_library(functions, out_dir, **library_arguments(functions), prefix=PREFIX, x_init=X_INIT,
                           motor_thrust=MOTOR_THRUST)


# ---------------------------------------------------------------------------------------------- helpers
def run(command: list[str], *, cwd: Path | None = None, timeout: float = TIMEOUT_S) -> subprocess.CompletedProcess:
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=timeout, check=False)


def assert_ok(result: subprocess.CompletedProcess) -> None:
    assert result.returncode == 0, (
        f"{result.args} exited with {result.returncode}\n--- stderr:\n{result.stderr}\n"
        f"--- stdout (start):\n{result.stdout[:2000]}"
    )


def parse_csv(text: str) -> tuple[list[str], np.ndarray]:
    lines = text.strip().splitlines()
    header = lines[0].split(",")
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return header, rows


def python_rk4(f: ca.Function, x0: np.ndarray, u: np.ndarray, p: np.ndarray, t_final: float, dt: float) -> np.ndarray:
    """RK4 with the in-memory Function, with main.c's step rule and operation order.

    The step is written here from ``f``; ``mapaccum`` chains the n steps inside CasADi, which saves
    4 n Python-level calls (seconds on a loaded machine) and does the same double arithmetic.
    """
    n = max(1, math.floor(t_final / dt + 0.5))
    h = t_final / n
    x, uu, pp = ca.MX.sym("x", x0.size), ca.MX.sym("u", u.size), ca.MX.sym("p", p.size)
    k1 = f(x, uu, pp)
    k2 = f(x + 0.5 * h * k1, uu, pp)
    k3 = f(x + 0.5 * h * k2, uu, pp)
    k4 = f(x + h * k3, uu, pp)
    step = ca.Function("rk4_step", [x, uu, pp], [x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)])
    chain = step.mapaccum("rk4_chain", n, [0], [0])
    trajectory = np.asarray(chain(x0, np.tile(u[:, None], (1, n)), np.tile(p[:, None], (1, n))))
    return trajectory[:, -1]


def random_input(name: str, size: int, rng: np.random.Generator) -> np.ndarray:
    """A random value of the named contract input, inside the region where the stand-ins are smooth."""
    if name == "x":
        scale = np.array([30.0, 0.01, 0.01, 0.3, 0.3, 0.3, 50.0, 1.0, 1.0, 2.0, 2.0, 2.0])
        return rng.uniform(-1.0, 1.0, size) * scale
    if name == "nu":
        return rng.uniform(-5.0, 5.0, size)
    if name == "wrench":
        return rng.uniform(-1000.0, 1000.0, size)
    if name == "mass":
        return np.array(P_DEFAULT[:10]) * rng.uniform(0.8, 1.2, size)
    if name == "p":
        return np.array(P_DEFAULT) * rng.uniform(0.8, 1.2, size)
    if name == "u":
        return rng.uniform(-500.0, 500.0, size)
    raise AssertionError(f"no sampler for input {name!r}")


# --------------------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def functions() -> list[ca.Function]:
    return make_functions()


@pytest.fixture(scope="module")
def c_dir(tmp_path_factory: pytest.TempPathFactory, functions: list[ca.Function]) -> Path:
    out = tmp_path_factory.mktemp("codegen") / "c"
    paths = write_library(out, functions)
    assert [p.name for p in paths] == FILES
    return out


@pytest.fixture(scope="module")
def make_dir(tmp_path_factory: pytest.TempPathFactory, c_dir: Path) -> Path:
    """A copy of the C folder built with its Makefile."""
    build = tmp_path_factory.mktemp("make") / "c"
    shutil.copytree(c_dir, build)
    assert_ok(run(["make", "-C", str(build)]))
    return build


@pytest.fixture(scope="module")
def shared_lib(tmp_path_factory: pytest.TempPathFactory, c_dir: Path) -> Path:
    return build_shared_library(c_dir, tmp_path_factory.mktemp("so"), prefix=PREFIX)


# ------------------------------------------------------------------------------------------------ tests
# -O2 (1.5 s) runs with the slow tests, which CI runs too
@pytest.mark.parametrize("opt", ["-O0", pytest.param("-O2", marks=pytest.mark.slow)])
def test_generated_c_compiles_under_strict_flags(c_dir: Path, tmp_path: Path, opt: str) -> None:
    for source in ("catapult_model.c", "main.c"):
        result = run(["gcc", *STRICT_CFLAGS, opt, "-c", str(c_dir / source), "-o", str(tmp_path / "a.o")])
        assert_ok(result)
        assert result.stderr == "", result.stderr


def test_unused_parameters_are_voided_not_pragma_silenced(c_dir: Path) -> None:
    model = (c_dir / "catapult_model.c").read_text()
    # That no parameter is left unused is what the strict-flags compile above proves (-Wextra includes
    # -Wunused-parameter, -Werror makes it fail); here: without a pragma that would hide it.
    assert "#pragma" not in model
    # Idempotent: every parameter that is still unused has its cast already.
    assert void_unused_parameters(model) == model


@pytest.mark.slow  # a shared-library build of the writer's output
def test_external_functions_match_in_memory(functions: list[ca.Function], shared_lib: Path) -> None:
    rng = np.random.default_rng(20240611)
    for f in functions:
        compiled = load_external(f.name(), shared_lib)
        assert compiled.name() == f"{PREFIX}_{f.name()}"
        assert compiled.name_in() == f.name_in() and compiled.name_out() == f.name_out()
        for _ in range(50):
            args = [random_input(f.name_in(i), f.numel_in(i), rng) for i in range(f.n_in())]
            expected, got = f.call(args), compiled.call(args)
            for k, (e, c) in enumerate(zip(expected, got, strict=True)):
                assert c.sparsity() == e.sparsity(), f"{f.name()} output {k}: sparsity differs"
                e_nz, c_nz = np.array(e.nonzeros()), np.array(c.nonzeros())
                assert np.all(np.isfinite(e_nz)), f"{f.name()} output {k} not finite at {args}"
                # 1e-12 relative: the C code does the same double arithmetic in the same order as CasADi's
                # virtual machine (no -ffast-math, no FP contraction under -std=c99), so only libm
                # last-bit differences could show.
                np.testing.assert_allclose(c_nz, e_nz, rtol=1e-12, atol=1e-12, err_msg=f"{f.name()}[{k}]")


@pytest.mark.slow  # a make build of the library and the example
def test_makefile_builds_static_library_and_example(make_dir: Path, tmp_path: Path) -> None:
    assert (make_dir / "libcatapult_model.a").is_file()
    assert (make_dir / "catapult_example").is_file()
    members = run(["ar", "t", str(make_dir / "libcatapult_model.a")])
    assert_ok(members)
    assert members.stdout.split() == ["catapult_model.o"]
    cleaned = tmp_path / "c"
    shutil.copytree(make_dir, cleaned)
    assert_ok(run(["make", "-C", str(cleaned), "clean"]))
    assert sorted(p.name for p in cleaned.iterdir()) == sorted(FILES)


@pytest.mark.slow
def test_cmake_configures_and_builds(c_dir: Path, tmp_path: Path) -> None:
    # The test extra installs cmake into the test environment (the README asks only for gcc and make).
    venv_cmake = Path(sys.executable).with_name("cmake")
    cmake = str(venv_cmake) if venv_cmake.is_file() else "cmake"
    build = tmp_path / "build"
    assert_ok(run([cmake, "-S", str(c_dir), "-B", str(build)]))
    assert_ok(run([cmake, "--build", str(build)]))
    assert (build / "libcatapult_model.a").is_file()
    result = run([str(build / "catapult_example"), "0.01", "1e-3"])
    assert_ok(result)
    header, rows = parse_csv(result.stdout)
    assert header == ["t", *X_NAMES]
    assert rows.shape == (2, 13)  # step 0 and the last step (10 steps < print_every = 100)


def test_example_matches_python_rk4(make_dir: Path, functions: list[ca.Function]) -> None:
    result = run([str(make_dir / "catapult_example")])  # defaults: 1.0 s, 1e-4 s, MOTOR_THRUST
    assert_ok(result)
    header, rows = parse_csv(result.stdout)
    assert header == ["t", *X_NAMES]
    assert rows.shape == (101, 13)  # 10_000 steps, a row every 100 steps and at step 0
    np.testing.assert_allclose(rows[:, 0], np.arange(101) * 1e-2, rtol=0, atol=1e-15)
    x0 = np.array([X_INIT.get(name, 0.0) for name in X_NAMES])
    np.testing.assert_array_equal(rows[0, 1:], x0)
    cart_ode = functions[[f.name() for f in functions].index("cart_ode")]
    expected = python_rk4(cart_ode, x0, np.array([MOTOR_THRUST, 0.0]), np.array(P_DEFAULT), 1.0, 1e-4)
    assert abs(expected[0]) > 1.0  # the motor did move the cart
    # 1e-9: same RK4 formula and operation order in double on both sides; what is left is the rounding of
    # 40_000 function evaluations (libm last bits), far below this; %.17g prints exactly.
    np.testing.assert_allclose(rows[-1, 1:], expected, rtol=1e-9, atol=1e-9)


def test_example_arguments_and_usage(make_dir: Path) -> None:
    example = str(make_dir / "catapult_example")
    result = run([example, "0.05", "1e-3", "200", "10", "7"])
    assert_ok(result)
    _, rows = parse_csv(result.stdout)
    np.testing.assert_allclose(rows[:, 0], [0, 0.007, 0.014, 0.021, 0.028, 0.035, 0.042, 0.049, 0.05], atol=1e-15)
    for bad in (["-1"], ["1", "0"], ["1", "x"], ["1", "1e-3", "1", "1", "0"], ["1", "2", "3", "4", "5", "6"]):
        result = run([example, *bad])
        assert result.returncode == 2, (bad, result.returncode, result.stderr)
        assert "usage:" in result.stderr


@pytest.mark.slow
def test_example_is_sanitizer_clean(c_dir: Path, make_dir: Path, tmp_path: Path) -> None:
    example = build_sanitized(c_dir, tmp_path / "sanitized")
    sanitized = run_sanitized(example)
    # Reference: the ordinary -O2 build of the same sources; the same double arithmetic gives the same digits.
    plain = run([str(make_dir / "catapult_example")])
    assert_ok(plain)
    assert sanitized.stdout == plain.stdout


@pytest.mark.slow
def test_example_is_valgrind_clean_where_installed(make_dir: Path) -> None:
    run_valgrind(make_dir / "catapult_example")


def test_no_heap_allocation(c_dir: Path, make_dir: Path) -> None:
    for name in ("catapult_model.c", "catapult_model.h", "main.c"):
        text = (c_dir / name).read_text()
        assert not HEAP_CALL.search(text), f"{name}: {HEAP_CALL.search(text)}"
    for obj in ("catapult_model.o", "main.o"):
        undefined = run(["nm", "-u", str(make_dir / obj)])
        assert_ok(undefined)
        symbols = {line.split()[-1] for line in undefined.stdout.splitlines() if line.strip()}
        assert not symbols & {"malloc", "calloc", "realloc", "free"}, symbols


def test_output_is_byte_identical_and_stamped(c_dir: Path, functions: list[ca.Function], tmp_path: Path) -> None:
    first, second, other_process = tmp_path / "one", tmp_path / "two", tmp_path / "three"
    assert write_library(first, functions) == [first / name for name in FILES]
    write_library(second, make_functions())
    script = (
        "import importlib.util, sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"  # the tests' helper modules (memcheck)
        f"spec = importlib.util.spec_from_file_location('codegen_test_copy', {str(Path(__file__))!r})\n"
        "module = importlib.util.module_from_spec(spec)\n"
        "spec.loader.exec_module(module)\n"
        "module.write_library(__import__('pathlib').Path(sys.argv[1]))\n"
    )
    assert_ok(run([sys.executable, "-c", script, str(other_process)], cwd=Path(__file__).parents[1]))
    for name in FILES:
        data = (c_dir / name).read_bytes()
        for folder in (first, second, other_process):
            assert (folder / name).read_bytes() == data, f"{name} differs in {folder.name}"
        first_line = data.decode().splitlines()[0]
        assert STAMP in first_line and first_line.startswith(("/* ", "# ")), first_line
        for variable in (str(tmp_path), str(c_dir), "/tmp", "catapult-codegen-"):
            assert variable not in data.decode(), f"{name} contains {variable!r}"
    # A rewrite with unchanged inputs leaves the files untouched.
    mtimes = {name: (first / name).stat().st_mtime_ns for name in FILES}
    write_library(first, functions)
    assert {name: (first / name).stat().st_mtime_ns for name in FILES} == mtimes


def test_params_header_indices_and_defaults(c_dir: Path) -> None:
    text = (c_dir / "catapult_params.h").read_text()
    assert re.search(r"^#define CATAPULT_NP (\d+)$", text, re.M).group(1) == str(NP)
    assert re.search(r"^#define CATAPULT_NX (\d+)$", text, re.M).group(1) == "12"
    p_macros = re.findall(r"^#define CATAPULT_P_(\w+) (\d+)$", text, re.M)
    assert p_macros == [(c_macro_name(name), str(i)) for i, name in enumerate(P_NAMES)]
    assert p_macros[0] == ("CART_MASS_KG", "0")
    assert ("LEVITATION_DECAY_LENGTH_M", str(P_NAMES.index("levitation.decay_length_m"))) in p_macros
    x_macros = re.findall(r"^#define CATAPULT_X_(\w+) (\d+)$", text, re.M)
    assert x_macros == [(c_macro_name(name), str(i)) for i, name in enumerate(X_NAMES)]
    assert x_macros[0] == ("X_F", "0")
    body = re.search(r"^#define CATAPULT_P_DEFAULT \{(.*?)\}", text, re.M | re.S).group(1)
    body = re.sub(r"/\*.*?\*/", "", body).replace("\\\n", " ")
    values = [float(v) for v in body.split(",")]
    assert len(values) == NP
    for value, expected in zip(values, P_DEFAULT, strict=True):
        assert value == expected and math.copysign(1.0, value) == math.copysign(1.0, expected)
    names = re.findall(r'"([^"]*)"', re.search(r"CATAPULT_P_NAMES \{(.*?)\}", text, re.S).group(1))
    assert names == P_NAMES
    # The comment block lists every parameter with its index on one line (whatever the layout of the line).
    comment_lines = [line for line in text.splitlines() if line.lstrip().startswith("*")]
    for i, name in enumerate(P_NAMES):
        assert any(re.search(rf"(?<![\w.]){i}(?![\w.]).*(?<![\w.]){re.escape(name)}(?![\w.])", line)
                   for line in comment_lines), name
    assert text.count("#ifndef CATAPULT_PARAMS_H") == 1 and text.rstrip().endswith("#endif /* CATAPULT_PARAMS_H */")


def test_params_header_compiles_and_round_trips_in_c(c_dir: Path, tmp_path: Path) -> None:
    probe = tmp_path / "probe.c"
    probe.write_text(
        '#include <stdio.h>\n#include "catapult_params.h"\n'
        "static const double p[CATAPULT_NP] = CATAPULT_P_DEFAULT;\n"
        'int main(void) { int i; for (i = 0; i < CATAPULT_NP; ++i) printf("%a\\n", p[i]);\n'
        "  return CATAPULT_P_CART_MASS_KG + CATAPULT_X_R - 11; }\n"
    )
    exe = tmp_path / "probe"
    assert_ok(run(["gcc", *STRICT_CFLAGS, "-I", str(c_dir), str(probe), "-o", str(exe)]))
    result = run([str(exe)])
    assert_ok(result)
    assert [float.fromhex(v) for v in result.stdout.split()] == P_DEFAULT


def test_macro_names() -> None:
    assert c_macro_name("cart.mass_kg") == "CART_MASS_KG"
    assert c_macro_name("levitation.decay_length_m") == "LEVITATION_DECAY_LENGTH_M"
    assert c_macro_name("rail[0]-y") == "RAIL_0__Y"


def _with_p_names(names: list[str]) -> dict[str, Layout]:
    return {"p": Layout("p", [Entry(n) for n in names])}


def test_invalid_arguments_are_rejected(functions: list[ca.Function], tmp_path: Path) -> None:
    good = library_arguments(functions)
    x_short = {"x": Layout("x", STATE.items[:-1])}
    x_sym = ca.SX.sym("x", 12)
    extra = ca.Function("extra", [x_sym], [x_sym], ["x"], ["X"])
    cases = [
        ({"signatures": signatures(functions, _with_p_names(["a.b", "a_b", *P_NAMES[2:]]))}, "both give"),
        ({"p_default": [math.nan, *P_DEFAULT[1:]]}, "finite"),
        ({"p_default": P_DEFAULT[:-1]}, "default values"),
        ({"stamp": "abc */ x"}, "stamp"),
        ({"signatures": signatures(functions, _with_p_names(["default", *P_NAMES[1:]]))}, "reserved"),
        ({"signatures": signatures(functions, x_short)}, "expected those of its signature"),
        ({"prefix": "9lives"}, "prefix"),
        ({"x_init": {"nope": 1.0}}, "do not exist"),
        ({"motor_force_range": (10.0, 300.0)}, "motor_force_range"),
        ({"motor_force_range": (-250.0, math.inf)}, "motor_force_range"),
        ({"motor_thrust": 301.0}, "motor_thrust"),
        ({"uav_max_thrust": "uav.nope"}, "uav_max_thrust"),
        ({"output_layouts": {k: v for k, v in OUTPUT_LAYOUTS.items() if k != "gaps"}}, "no layout"),
        ({"signatures": {}}, "has no signature"),
    ]
    for change, message in cases:
        with pytest.raises(ValueError, match=message):
            write_c_library(functions, tmp_path / "bad", **{**good, "prefix": PREFIX, "motor_thrust": MOTOR_THRUST,
                                                            **change})
    without_cart_ode = [f for f in functions if f.name() != "cart_ode"]
    with pytest.raises(ValueError, match="cart_ode"):
        write_c_library(without_cart_ode, tmp_path / "bad", **good)
    # An output X would define the entry macros CATAPULT_X_* of the state x again (and CATAPULT_EXTRA_X_INDEX).
    with pytest.raises(ValueError, match="CATAPULT_X_X_F would be defined twice"):
        write_c_library([*functions, extra], tmp_path / "bad",
                        **{**good, "signatures": signatures([*functions, extra]),
                           "output_layouts": {**OUTPUT_LAYOUTS, "X": Layout("X", STATE.items)}})
    assert not (tmp_path / "bad").exists()


def test_renamed_function_generates_the_same_code(functions: list[ca.Function], tmp_path: Path) -> None:
    # The prefix is given by renaming each Function; the C of the renamed one must be the original's, name aside.
    def generate(f: ca.Function, folder: Path) -> str:
        generator = ca.CodeGenerator("m.c", {"with_header": False, "verbose": True})
        generator.add(f)
        generator.generate(str(folder) + "/")
        return (folder / "m.c").read_text()

    for k, f in enumerate(functions):
        (tmp_path / f"a{k}").mkdir()
        (tmp_path / f"b{k}").mkdir()
        renamed = _renamed(f, f"{PREFIX}_{f.name()}")
        assert renamed.name() == f"{PREFIX}_{f.name()}" and renamed.name_in() == f.name_in()
        original = generate(f, tmp_path / f"a{k}")
        assert generate(renamed, tmp_path / f"b{k}").replace(f"{PREFIX}_{f.name()}", f.name()) == original, f.name()


def test_every_global_symbol_is_prefixed(make_dir: Path, functions: list[ca.Function]) -> None:
    # nm lists what the object exports: each must start with the prefix, and every function is there.
    listing = run(["nm", "-g", "--defined-only", str(make_dir / "catapult_model.o")])
    assert_ok(listing)
    symbols = {line.split()[-1] for line in listing.stdout.splitlines() if line.strip()}
    assert symbols and all(s.startswith(f"{PREFIX}_") for s in symbols), sorted(symbols)
    for f in functions:
        assert {f"{PREFIX}_{f.name()}", f"{PREFIX}_{f.name()}_work", f"{PREFIX}_{f.name()}_sparsity_out"} <= symbols
        assert f.name() not in symbols


def _header_blocks(text: str) -> dict[str, str]:
    """The documentation block of each function in the model header, by function symbol."""
    return {m.group(1): m.group(0) for m in re.finditer(r"^/\* (catapult_\w+): .*?\*/", text, re.M | re.S)}


def test_header_documents_every_input_and_output(c_dir: Path, functions: list[ca.Function]) -> None:
    text = (c_dir / "catapult_model.h").read_text()
    blocks = _header_blocks(text)
    sigs = signatures(functions)
    for f in functions:
        block = blocks[f"{PREFIX}_{f.name()}"]
        assert f"stand-in {f.name()}." in block.splitlines()[0]
        for i, layout in enumerate(sigs[f.name()].inputs):
            assert f"arg[{i}] {layout.name}[{layout.size}]" in block
            if layout.name != "p":  # p is listed once, in catapult_params.h
                for k, entry in enumerate(layout.items):
                    assert re.search(rf"^ \*\s+{k}  {re.escape(entry.name)} \[{re.escape(entry.unit)}\]", block, re.M)
        for i in range(f.n_out()):
            name = f.name_out(i)
            if f.size2_out(i) == 1:
                assert f"res[{i}] {name}[{f.size1_out(i)}]" in block
                for k, entry in enumerate(OUTPUT_LAYOUTS[name].items):
                    assert re.search(rf"^ \*\s+{k}  {re.escape(entry.name)} \[{re.escape(entry.unit)}\]", block, re.M)
            else:
                sp = f.sparsity_out(i)
                assert f"res[{i}] {name}: {sp.size1()} x {sp.size2()} matrix, {sp.nnz()} nonzeros" in block
                colind, row = sp.colind(), sp.row()
                for j in range(sp.size2()):
                    rows = " ".join(map(str, row[colind[j]:colind[j + 1]])) or "-"
                    assert re.search(rf"column {j}: .*rows {rows}$", block, re.M), (f.name(), j)


def test_header_macros_agree_with_the_compiled_functions(c_dir: Path, functions: list[ca.Function],
                                                         tmp_path: Path) -> None:
    # A C probe checks every INDEX/SIZE/OFFSET macro against the library's own queries (name_in/out, the
    # sparsity's nonzero count) and the entry macros against the contract layouts' positions.
    checks = []
    sigs = signatures(functions)
    for f in functions:
        sym, up = f"{PREFIX}_{f.name()}", f"CATAPULT_{c_macro_name(f.name())}"
        for kind, n, name_of, sparsity in (("in", f.n_in(), f.name_in, "sparsity_in"),
                                           ("out", f.n_out(), f.name_out, "sparsity_out")):
            offset = 0
            for i in range(n):
                port = f"{up}_{c_macro_name(name_of(i))}"
                nnz = f.sparsity_in(i).nnz() if kind == "in" else f.sparsity_out(i).nnz()
                checks += [f"CHECK({port}_INDEX == {i} && "
                           f'strcmp({sym}_name_{kind}({port}_INDEX), "{name_of(i)}") == 0);',
                           f"CHECK({port}_SIZE == nnz({sym}_{sparsity}({port}_INDEX)) && {port}_SIZE == {nnz});",
                           f"CHECK({port}_OFFSET == {offset});"]
                offset += nnz
            checks.append(f"CHECK({up}_{kind.upper()}_SIZE == {offset});")
        for layout in sigs[f.name()].inputs:
            if layout.name == "u":
                checks += [f"CHECK({up}_U_{c_macro_name(e)} == {layout.index(e)});" for e in layout.names]
    checks += [f"CHECK(CATAPULT_X_{c_macro_name(e)} == {STATE.index(e)});" for e in STATE.names]
    checks += [f"CHECK(CATAPULT_U_{c_macro_name(e)} == {CART_INPUTS.index(e)});" for e in CART_INPUTS.names]
    checks += [f"CHECK(CATAPULT_NX == 12 && CATAPULT_NU == 2 && CATAPULT_NP == {NP});",
               "CHECK(CATAPULT_GAPS_REAR_LEFT == 2 && CATAPULT_NU_DOT_QDOT == 4 && CATAPULT_XDOT_UDOT == 6);",
               "CHECK(CATAPULT_MOTOR_MIN_FORCE_N == -250.0 && CATAPULT_MOTOR_MAX_FORCE_N == 300.0);"]
    probe = tmp_path / "probe.c"
    probe.write_text(
        '#include <stdio.h>\n#include <string.h>\n#include "catapult_model.h"\n'
        "static int failed = 0;\n"
        '#define CHECK(c) do { if (!(c)) { printf("failed: %s\\n", #c); failed = 1; } } while (0)\n'
        "static casadi_int nnz(const casadi_int* sp) { return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]]; }\n"
        "int main(void) {\n" + "\n".join("  " + c for c in checks) + "\n  return failed;\n}\n")
    exe = tmp_path / "probe"
    assert_ok(run(["gcc", *STRICT_CFLAGS, "-I", str(c_dir), str(probe), str(c_dir / "catapult_model.c"), "-o",
                   str(exe), "-lm"]))
    result = run([str(exe)])
    assert result.returncode == 0 and result.stdout == "", result.stdout
    assert len(checks) > 100  # every port of every function was checked


def test_example_refuses_thrust_outside_its_range(make_dir: Path) -> None:
    example = str(make_dir / "catapult_example")
    low, high = MOTOR_RANGE
    for motor, uav, field in (("1e6", "0", "motor_thrust_N"), ("-1e6", "0", "motor_thrust_N"),
                              (repr(high * (1 + 1e-15)), "0", "motor_thrust_N"), ("100", "-1", "uav_thrust_N"),
                              ("100", "12.5", "uav_thrust_N")):
        result = run([example, "0.01", "1e-3", motor, uav])
        assert result.returncode == 2, (motor, uav, result.returncode)
        assert result.stdout == ""  # refused before any row
        assert result.stderr.startswith(f"{field} = "), result.stderr
    assert "expected -250 <= motor_thrust_N <= 300" in run([example, "1", "1e-3", "1e6"]).stderr
    assert "expected 0 <= uav_thrust_N <= 12 (uav.max_thrust_N)" in run([example, "1", "1e-3", "1", "13"]).stderr
    # The limits themselves are admissible.
    for motor, uav in ((repr(low), "0"), (repr(high), "12")):
        assert_ok(run([example, "0.01", "1e-3", motor, uav]))


def test_void_unused_parameters_on_casadi_shaped_c() -> None:
    # CasADi's layout: heads on one line at column 0 ending in "{", bodies closed by "}" at column 0. A name
    # that appears only in a comment or a string literal does not count as a use.
    src = (
        "/* f:(x)->(y) */\n"
        "static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {\n"
        "  casadi_real a0;\n  /* #0: @0 = w[0] */\n  a0=arg[0] ? arg[0][0] : 0;\n  if (res[0]!=0) res[0][0]=a0;\n"
        "  return 0;\n}\n\n"
        "CASADI_SYMBOL_EXPORT void f_release(int mem) {\n}\n\n"
        "CASADI_SYMBOL_EXPORT const char* f_name_in(casadi_int i) {\n  switch (i) {\n    case 0: return \"mem\";\n"
        "    default: return 0;\n  }\n}\n"
        "CASADI_SYMBOL_EXPORT casadi_int f_n_in(void) { return 1;}\n"
    )
    out = void_unused_parameters(src)
    assert ("int mem) {\n  (void)iw; (void)w; (void)mem; /* unused parameters */\n  casadi_real a0;" in out)
    assert "f_release(int mem) {\n  (void)mem; /* unused parameters */\n}" in out
    assert out.count("(void)") == src.count("(void)") + 4  # i is used by f_name_in; f_n_in has none
    assert void_unused_parameters(out) == out
