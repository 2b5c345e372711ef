"""Tests of the repository's generated C library (``generated/c``), built in temporary copies.

* It builds with its own Makefile and compiles clean under ``gcc -std=c99 -Wall -Wextra -Wmissing-prototypes
  -Werror -pedantic``; its CMake project installs a package that a consumer's ``find_package`` finds.
* The header documents every function of the contract, input by input and output by output, with the
  contract's element names and units; the example refuses a thrust outside the motor's range.
* Every function of the shared library (:func:`derivation.codegen_c.build_shared_library`, loaded with
  :func:`derivation.codegen_c.load_external`) equals the ``generated/NAME.casadi`` Function.
* The example ``catapult_example`` runs clean under AddressSanitizer and UndefinedBehaviorSanitizer (and
  under valgrind where it is installed, :mod:`memcheck`), and its last row equals a classical RK4
  integration of ``catapult.runtime.functions.load("cart_ode")`` written here in Python with the same steps.

Nothing is built inside ``generated/``: the folder is copied first.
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
from scipy.spatial.transform import Rotation

from catapult.contract.model import FUNCTIONS, OUTPUTS
from catapult.contract.schema import param
from catapult.model.equilibrium import static_equilibrium
from catapult.model.parameters import P_NAMES
from catapult.runtime import functions as generated_functions
from derivation.codegen_c import STRICT_CFLAGS, build_shared_library, load_external
from derivation.export import GENERATED_DIR, X_NAMES

C_DIR = GENERATED_DIR / "c"
TIMEOUT_S = 300.0
#: The example's run: t_final [s], dt [s], motor thrust [N], UAV thrust [N] (short: valgrind is ~50x slower).
T_FINAL, DT, MOTOR_THRUST, UAV_THRUST = 0.05, 1e-4, 117.6, 0.0


# ------------------------------------------------------------------------------------------------ helpers
def run(command: list[str], *, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``command`` and capture its output (text)."""
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT_S, check=False)


def assert_ok(result: subprocess.CompletedProcess) -> None:
    """Fail with the command's stderr unless it exited with 0."""
    assert result.returncode == 0, f"{result.args} exited with {result.returncode}:\n{result.stderr[-4000:]}"


def default_p_from_header(header: Path) -> np.ndarray:
    """The default parameter vector ``CATAPULT_P_DEFAULT`` of ``catapult_params.h`` (``%.17g`` literals)."""
    text = header.read_text()
    body = re.search(r"^#define CATAPULT_P_DEFAULT \{(.*?)\}", text, re.M | re.S)
    assert body is not None, "CATAPULT_P_DEFAULT not found"
    values = re.sub(r"/\*.*?\*/", "", body.group(1)).replace("\\\n", " ")
    return np.array([float(v) for v in values.split(",")])


def rk4(f: ca.Function, x0: np.ndarray, u: np.ndarray, p: np.ndarray, t_final: float, dt: float) -> np.ndarray:
    """Classical fixed-step RK4 of ``xdot = f(x, u, p)`` with the step rule documented in ``main.c``.

    Parameters
    ----------
    f : casadi.Function
        ``cart_ode(x, u, p) -> xdot``.
    x0, u, p : numpy.ndarray
        Initial state, constant inputs, parameters.
    t_final, dt : float
        Horizon and requested step [s]: ``n = round(t_final / dt)`` steps of ``t_final / n``.

    Returns
    -------
    numpy.ndarray
        The state at ``t_final``.
    """
    n = max(1, math.floor(t_final / dt + 0.5))
    h = t_final / n

    def ode(x: np.ndarray) -> np.ndarray:
        return np.array(f(x, u, p)).ravel()

    x = x0.copy()
    for _ in range(n):
        k1 = ode(x)
        k2 = ode(x + 0.5 * h * k1)
        k3 = ode(x + 0.5 * h * k2)
        k4 = ode(x + h * k3)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def random_input(name: str, size: int, rng: np.random.Generator, p_default: np.ndarray) -> np.ndarray:
    """A random value of a contract input in the region where the model is smooth and finite."""
    if name == "x":  # level base: gaps of 4-16 mm, small angles, 0-25 m/s
        low = [0, -0.005, -0.043, -0.02, -0.02, -0.05, 0, -0.5, -0.5, -1, -1, -1]
        high = [10, 0.005, -0.037, 0.02, 0.02, 0.05, 25, 0.5, 0.5, 1, 1, 1]
        return rng.uniform(low, high)
    if name == "x2":  # the two-body state: two such states
        return np.concatenate([random_input("x", 12, rng, p_default) for _ in range(2)])
    if name == "u":
        return rng.uniform([-300.0, 0.0][:size], [400.0, 12.0][:size])
    if name == "p":
        return p_default * rng.uniform(0.95, 1.05, size)
    if name == "nu":
        return rng.uniform(-5, 5, size)
    if name == "wrench":
        return rng.uniform(-500, 500, size)
    if name == "mass":  # cart + UAV about the cart's CoM: m, S, I, products (a positive definite body)
        base = np.array([6.0, 0.0, 0.0, -0.3, 0.18, 0.2, 0.26, 0.0, 0.0, 0.0])
        return base + rng.uniform(-0.01, 0.01, size) * np.array([50, 1, 1, 5, 1, 1, 1, 0.1, 0.1, 0.1])
    raise AssertionError(f"no sampler for input {name!r}")


# ----------------------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def c_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    copy = tmp_path_factory.mktemp("generated_c") / "c"
    shutil.copytree(C_DIR, copy)
    return copy


@pytest.fixture(scope="module")
def make_build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of generated/c built with its Makefile."""
    build = tmp_path_factory.mktemp("make") / "c"
    shutil.copytree(C_DIR, build)
    assert_ok(run(["make", "-C", str(build)]))
    return build


@pytest.fixture(scope="module")
def shared_lib(tmp_path_factory: pytest.TempPathFactory, c_copy: Path) -> Path:
    return build_shared_library(c_copy, tmp_path_factory.mktemp("so"))


@pytest.fixture(scope="module")
def p_default(c_copy: Path) -> np.ndarray:
    p = default_p_from_header(c_copy / "catapult_params.h")
    assert p.size == len(P_NAMES)
    return p


# -------------------------------------------------------------------------------------------------- tests
@pytest.mark.slow  # the Makefile's build of the library and the example (about 11 s); CI runs the slow suite
def test_makefile_builds_the_library_and_the_example(make_build: Path) -> None:
    assert (make_build / "libcatapult_model.a").is_file()
    assert (make_build / "catapult_example").is_file()
    assert not (C_DIR / "catapult_model.o").exists(), "something was built inside generated/c"


@pytest.mark.slow  # two strict-flag builds of the generated C
@pytest.mark.parametrize("source", ["catapult_model.c", "main.c"])
def test_compiles_clean_under_strict_flags(source: str, c_copy: Path, tmp_path: Path) -> None:
    # -O0 here; the Makefile and build_shared_library compile at -O2 with the same warning flags, and some
    # warnings (-Wmaybe-uninitialized) only appear with optimisation, so both levels are covered.
    result = run(["gcc", *STRICT_CFLAGS, "-O0", "-c", str(c_copy / source), "-o", str(tmp_path / "out.o")])
    assert_ok(result)
    assert result.stderr == ""


def test_params_header_matches_the_parameter_layout(c_copy: Path) -> None:
    text = (c_copy / "catapult_params.h").read_text()
    assert re.search(r"^#define CATAPULT_NP (\d+)$", text, re.M).group(1) == str(len(P_NAMES))
    names = re.findall(r'"([^"]*)"', re.search(r"CATAPULT_P_NAMES \{(.*?)\}", text, re.S).group(1))
    assert names == list(P_NAMES)


@pytest.mark.slow  # 12 shared-library comparisons against the CasADi Functions, a compile first
@pytest.mark.parametrize("name", generated_functions.FUNCTION_NAMES)
def test_shared_library_equals_casadi_function(name: str, shared_lib: Path, p_default: np.ndarray) -> None:
    reference, compiled = generated_functions.load(name), load_external(name, shared_lib)
    assert compiled.name_in() == reference.name_in() and compiled.name_out() == reference.name_out()
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(30):
        args = [random_input(reference.name_in(i), reference.numel_in(i), rng, p_default)
                for i in range(reference.n_in())]
        for k, (expected, got) in enumerate(zip(reference.call(args), compiled.call(args), strict=True)):
            assert got.sparsity() == expected.sparsity(), f"{name} output {k}: sparsity differs"
            e, c = np.array(expected.nonzeros()), np.array(got.nonzeros())
            assert np.all(np.isfinite(e)), f"{name} output {k} not finite"
            # 1e-12: the C code is CasADi's own instruction list in double precision (no -ffast-math), so
            # only last-bit differences of libm could show.
            np.testing.assert_allclose(c, e, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(e), initial=0.0)),
                                       err_msg=f"{name}.{reference.name_out(k)}")


def _example_args() -> list[str]:
    return [str(T_FINAL), str(DT), repr(MOTOR_THRUST), repr(UAV_THRUST)]


@pytest.fixture(scope="module")
def sanitized_run(tmp_path_factory: pytest.TempPathFactory) -> subprocess.CompletedProcess:
    """The example built from a copy of generated/c under ASan/UBSan, run clean (any finding fails)."""
    example = build_sanitized(C_DIR, tmp_path_factory.mktemp("sanitized") / "c")
    return run_sanitized(example, *_example_args())


@pytest.mark.slow
def test_example_is_valgrind_clean_where_installed(make_build: Path,
                                                   sanitized_run: subprocess.CompletedProcess) -> None:
    result = run_valgrind(make_build / "catapult_example", *_example_args())
    # The same arithmetic on the same inputs: the -O2 and the sanitised -O1 builds print the same digits.
    assert result.stdout == sanitized_run.stdout


@pytest.mark.slow  # builds the library and the example with ASan/UBSan (~10 s)
def test_example_is_sanitizer_clean_and_matches_python_rk4(sanitized_run: subprocess.CompletedProcess,
                                                           p_default: np.ndarray) -> None:
    result = sanitized_run
    lines = result.stdout.strip().splitlines()
    assert lines[0].split(",") == ["t", *X_NAMES]
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert rows.shape == (6, 13)  # 500 steps: step 0, every 100 steps
    np.testing.assert_allclose(rows[:, 0], np.linspace(0, T_FINAL, 6), rtol=0, atol=1e-15)
    x0 = rows[0, 1:]
    cart_ode = generated_functions.load("cart_ode")
    u = np.array([MOTOR_THRUST, UAV_THRUST])
    # The example starts from the static equilibrium of the default parameters (found here again).
    np.testing.assert_allclose(x0, static_equilibrium(cart_ode, p_default).state, rtol=0, atol=1e-12)
    expected = rk4(cart_ode, x0, u, p_default, T_FINAL, DT)
    # 1e-9: the same RK4 formula and operation order in double precision on both sides; what is left is
    # libm last bits over 2000 evaluations; %.17g prints the doubles exactly.
    np.testing.assert_allclose(rows[-1, 1:], expected, rtol=1e-9, atol=1e-9)
    # Physics: the thrust is the only force along x_f (levitation acts in the y_m z_m plane), so the centre
    # of mass of cart + UAV moves F t^2 / (2 m) in 0.05 s (drag at ~1 m/s is ~1e-4 of the thrust). The pole
    # (the cart's CoM) does not: the thrust below the CoM pitches the pair nose-up.
    m_b = p_default[P_NAMES.index("uav.mass_kg")]
    m = p_default[P_NAMES.index("cart.mass_kg")] + m_b
    r_com = m_b / m * np.array([p_default[P_NAMES.index(f"uav.cg_{axis}_m")] for axis in "xyz"])
    assert p_default[P_NAMES.index("track.base_inclination_rad")] == 0.0  # level base: x_m = x_f
    phi, theta, psi = rows[-1, 4:7]
    x_com = rows[-1, 1] + (Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix() @ r_com)[0]
    assert x_com == pytest.approx(MOTOR_THRUST * T_FINAL**2 / (2 * m), rel=1e-3)


#: A tilted, banked base with every offset that is zero by default made non-zero: the C library must agree with
#: CasADi where the default parameters would hide a wrong sign (``p_default * U(0.95, 1.05)`` keeps zeros zero).
OFF_DEFAULT = {"track.base_inclination_rad": 0.1, "track.base_bank_rad": 0.05, "cart.motor_x_m": 0.03,
               "cart.inertia_xy_kgm2": 0.002, "cart.inertia_xz_kgm2": -0.003, "cart.inertia_yz_kgm2": 0.001,
               "uav.cg_x_m": 0.02, "uav.cg_y_m": 0.01, "uav.hook_x_m": 0.01, "uav.hook_y_m": -0.005,
               "uav.mount_pitch_rad": 0.07}


def state_over_inclined_rails(rng: np.random.Generator, p: np.ndarray) -> np.ndarray:
    """A random state of the pair a few millimetres above the rails of a tilted, banked base.

    The pole is drawn in the magnetic frame (x_m along the rails, 4-9 mm above the rail plane z_m = 0 once
    the container depth is added) and taken to f with ``R_m/f`` of (5.5) (roll-pitch-yaw ``ZYX`` with the m/f
    angles, scipy's convention for the same rotation). Velocities and rates as in :func:`random_input`.
    """
    theta_mf = p[P_NAMES.index("track.base_inclination_rad")]
    phi_mf = p[P_NAMES.index("track.base_bank_rad")]
    depth = p[P_NAMES.index("cart.container_z_m")]
    r_m = rng.uniform([0.0, -0.005, -depth - 0.009], [10.0, 0.005, -depth - 0.004])
    r_f = Rotation.from_euler("ZYX", [0.0, theta_mf, phi_mf]).as_matrix() @ r_m
    rest = rng.uniform([-0.005, -0.005, -0.05, 0, -0.5, -0.5, -1, -1, -1], [0.005, 0.005, 0.05, 25, 0.5, 0.5, 1, 1, 1])
    return np.concatenate([r_f, rest])


@pytest.mark.slow  # the shared library's build (2-3 s), shared with the comparison above
@pytest.mark.parametrize("name", ["cart_ode", "cart_outputs", "cart_alone_ode", "uav_ode", "release_state"])
def test_shared_library_equals_casadi_on_an_inclined_base_with_offsets(name: str, shared_lib: Path,
                                                                        p_default: np.ndarray) -> None:
    reference, compiled = generated_functions.load(name), load_external(name, shared_lib)
    outputs = generated_functions.load("cart_outputs")
    rng = np.random.default_rng(sum(map(ord, name)) + 1)
    base = p_default.copy()
    for key, value in OFF_DEFAULT.items():
        base[P_NAMES.index(key)] = value
    for _ in range(20):
        p = base * rng.uniform(0.95, 1.05, base.size)
        x = state_over_inclined_rails(rng, p)
        u_motor = np.array([rng.uniform(-300.0, 400.0), rng.uniform(0.0, 12.0)])
        # The premise: the construction puts all four containers 4-9 mm (+/- 2 mm of the small roll and pitch) above
        # their rails, where the levitation law is smooth.
        gaps = np.array(outputs(x, u_motor, p)[0]).ravel()
        assert np.all((gaps > 0.0) & (gaps < 0.03)), gaps
        args = {"x": x, "u": u_motor, "p": p}
        call = [args[reference.name_in(i)][: reference.numel_in(i)] for i in range(reference.n_in())]
        for k, (expected, got) in enumerate(zip(reference.call(call), compiled.call(call), strict=True)):
            e, c = np.array(expected.nonzeros()), np.array(got.nonzeros())
            assert np.all(np.isfinite(e)), f"{name} output {k} not finite"
            # 1e-12: the same instruction list in double precision (see the level-base test above).
            np.testing.assert_allclose(c, e, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(e), initial=0.0)),
                                       err_msg=f"{name}.{reference.name_out(k)}")


def _block(header: str, symbol: str) -> str:
    """The documentation block of the function ``symbol`` in the model header."""
    found = re.search(rf"^/\* {symbol}: .*?\*/", header, re.M | re.S)
    assert found is not None, f"{symbol} is not documented"
    return found.group(0)


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_header_documents_the_contract_function(name: str, c_copy: Path) -> None:
    # Expected text from the contract: its doc line, every input and column output with size and each element
    # with its unit in order, and the matrix outputs' sizes.
    sig = FUNCTIONS[name]
    block = _block((c_copy / "catapult_model.h").read_text(), f"catapult_{name}")
    assert block.splitlines()[0] == f"/* catapult_{name}: {sig.doc}."
    ports = [(f"arg[{i}]", layout.name, layout.size, layout) for i, layout in enumerate(sig.inputs)]
    ports += [(f"res[{i}]", n, rows, OUTPUTS[n] if cols == 1 else None)
              for i, (n, rows, cols) in enumerate(sig.outputs)]
    for where, port, size, layout in ports:
        if layout is None:
            assert re.search(rf"{re.escape(where)} {port}: {size} x \d+ matrix", block), (where, port)
            continue
        at = block.index(f"{where} {port}[{size}]")
        if port == "p":  # listed once in catapult_params.h
            continue
        lines = block[at:].splitlines()[1:1 + layout.size]
        for k, entry in enumerate(layout.items):
            expected = rf" \*\s+{k}  {re.escape(entry.name)} \[{re.escape(entry.unit)}\]"
            assert re.match(expected, lines[k]), (port, lines[k])


def test_params_header_lists_units_and_the_motor_range(c_copy: Path) -> None:
    text = (c_copy / "catapult_params.h").read_text()
    assert " *    7  cart.mass_kg [kg] = " in text
    limit = param("motor.max_force_N").default  # the schema's, 400 N
    assert re.search(rf"^#define CATAPULT_MOTOR_MAX_FORCE_N {limit:.1f}$", text, re.M)
    assert re.search(rf"^#define CATAPULT_MOTOR_MIN_FORCE_N \(-{limit:.1f}\)$", text, re.M)


@pytest.mark.slow  # the Makefile's build, shared with the test above
def test_example_refuses_a_thrust_beyond_the_motor(make_build: Path) -> None:
    # The case: 1e6 N, which the model would take and fly the cart 2.8 km. The range is the schema's
    # motor.max_force_N either way; the UAV thrust is bounded by uav.max_thrust_N of p.
    example = str(make_build / "catapult_example")
    limit = param("motor.max_force_N").default
    for motor, uav in (("1e6", "0"), ("-1e6", "0"), (repr(limit + 0.5), "0"), ("100", "-1"),
                       ("100", repr(param("uav.max_thrust_N").default + 1))):
        result = run([example, "0.01", "1e-3", motor, uav])
        assert result.returncode == 2 and result.stdout == "", (motor, uav, result.returncode)
        assert "expected" in result.stderr and len(result.stderr.splitlines()) == 1, result.stderr
    assert f"expected -{limit:g} <= motor_thrust_N <= {limit:g}" in run([example, "1", "1e-3", "1e6"]).stderr
    for motor in (repr(limit), repr(-limit)):
        assert_ok(run([example, "0.01", "1e-3", motor, "0"]))


_CONSUMER_CMAKE = """cmake_minimum_required(VERSION 3.13)
project(consumer LANGUAGES C)
find_package(catapult_model REQUIRED)
add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE catapult_model::catapult_model)
"""
#: A program of the engineer's: xdot of the attached pair at rest with a thrust, by the header's macros only.
_CONSUMER_C = """#include <stdio.h>
#include "catapult_model.h"
int main(void) {
  static const casadi_real p[CATAPULT_NP] = CATAPULT_P_DEFAULT;
  casadi_real x[CATAPULT_NX] = {0}, u[CATAPULT_NU] = {0}, xdot[CATAPULT_NX];
  const casadi_real* arg[catapult_cart_ode_SZ_ARG + 1];
  casadi_real* res[catapult_cart_ode_SZ_RES + 1];
  casadi_int iw[catapult_cart_ode_SZ_IW + 1];
  casadi_real w[catapult_cart_ode_SZ_W + 1];
  int i;
  u[CATAPULT_U_F_MOTOR] = 100.0;
  arg[CATAPULT_CART_ODE_X_INDEX] = x;
  arg[CATAPULT_CART_ODE_U_INDEX] = u;
  arg[CATAPULT_CART_ODE_P_INDEX] = p;
  res[CATAPULT_CART_ODE_XDOT_INDEX] = xdot;
  if (catapult_cart_ode(arg, res, iw, w, 0)) return 1;
  for (i = 0; i < CATAPULT_NX; ++i) printf("%.17g\\n", xdot[i]);
  printf("%.17g\\n", xdot[CATAPULT_XDOT_UDOT]);
  return 0;
}
"""


@pytest.mark.slow  # configures, builds and installs the library, then configures and builds a consumer (~10 s)
def test_cmake_installs_a_package_that_find_package_finds(c_copy: Path, tmp_path: Path, p_default: np.ndarray) -> None:
    venv_cmake = Path(sys.executable).with_name("cmake")  # the test extra's cmake (PyPI package)
    cmake = str(venv_cmake) if venv_cmake.is_file() else "cmake"
    build, prefix = tmp_path / "build", tmp_path / "prefix"
    assert_ok(run([cmake, "-S", str(c_copy), "-B", str(build), "-DCATAPULT_BUILD_EXAMPLE=OFF"]))
    assert_ok(run([cmake, "--build", str(build)]))
    assert_ok(run([cmake, "--install", str(build), "--prefix", str(prefix)]))
    installed = {p.relative_to(prefix).as_posix() for p in prefix.rglob("*") if p.is_file()}
    lib = next(p for p in installed if p.endswith("libcatapult_model.a"))
    libdir = lib.rsplit("/", 1)[0]
    assert {"include/catapult_model.h", "include/catapult_params.h",
            f"{libdir}/cmake/catapult_model/catapult_modelConfig.cmake",
            f"{libdir}/cmake/catapult_model/catapult_modelTargets.cmake"} <= installed, sorted(installed)
    consumer = tmp_path / "consumer"
    consumer.mkdir()
    (consumer / "CMakeLists.txt").write_text(_CONSUMER_CMAKE)
    (consumer / "consumer.c").write_text(_CONSUMER_C)
    assert_ok(run([cmake, "-S", str(consumer), "-B", str(consumer / "build"), f"-DCMAKE_PREFIX_PATH={prefix}"]))
    assert_ok(run([cmake, "--build", str(consumer / "build")]))
    result = run([str(consumer / "build" / "consumer")])
    assert_ok(result)
    values = [float(v) for v in result.stdout.split()]
    # Reference: the same function from generated/cart_ode.casadi on CasADi's virtual machine; 1e-12 as above.
    expected = np.array(generated_functions.load("cart_ode", compiled=False)(np.zeros(12), [100.0, 0.0],
                                                                               p_default)).ravel()
    np.testing.assert_allclose(values[:-1], expected, rtol=1e-12, atol=1e-12)
    assert values[-1] == values[6]  # CATAPULT_XDOT_UDOT is entry 6 of xdot, as in the contract's order


@pytest.mark.parametrize("name", generated_functions.FUNCTION_NAMES)
def test_runtime_builds_the_shipped_c_under_the_contract_names(name: str, p_default: np.ndarray) -> None:
    # The shipped symbols are catapult_NAME; the runtime builds the same source without the prefix, so the
    # Function it loads is the External "NAME", equal to the serialised SX Function of generated/NAME.casadi.
    compiled = generated_functions.load(name)
    assert compiled.class_name() == "External" and compiled.name() == name
    assert generated_functions.symbolic(compiled).class_name() == "SXFunction"
    reference = generated_functions.load(name, compiled=False)
    rng = np.random.default_rng(sum(map(ord, name)) + 7)
    args = [random_input(reference.name_in(i), reference.numel_in(i), rng, p_default) for i in range(reference.n_in())]
    for k, (expected, got) in enumerate(zip(reference.call(args), compiled.call(args), strict=True)):
        e, c = np.array(expected.nonzeros()), np.array(got.nonzeros())
        # 1e-12: the same instruction list in double precision (see test_shared_library_equals_casadi_function).
        np.testing.assert_allclose(c, e, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(e), initial=0.0)),
                                   err_msg=f"{name}.{reference.name_out(k)}")
