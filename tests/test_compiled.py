"""Tests of the compiled-function cache (:mod:`catapult.runtime.compiled`) and of the compiled model functions.

* Every exported function, compiled from the shipped C library, gives the outputs of its SX Function (the
  virtual machine) to 1e-12 relative at random physical states; compiled derivatives equal CasADi's own.
* The cache: a changed Function gets a new entry, the same Function is built once, a corrupted or
  truncated entry is rebuilt, two processes building one entry at once both succeed and leave one valid
  entry, a folder that cannot be written still gives correct (compiled) Functions with one warning.
* No compiler on ``PATH``, ``CC`` pointing nowhere, or a failing compiler: the virtual machine, with exactly
  one :class:`~catapult.runtime.compiled.CompileWarning`, and a whole launch simulated that way in a fresh process.

Builds for the cache tests use small Functions (a fraction of a second each); the model library is built
once per session into the session's cache (``tests/conftest.py``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig, model_vector
from catapult.runtime import compiled, functions

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _fresh_warnings():
    compiled.reset_warnings()
    yield
    compiled.reset_warnings()


def small_function(scale: float = 2.0, name: str = "small") -> ca.Function:
    """A small SX Function ``(x[3], y[2]) -> (a[3], b)``; ``scale`` changes it."""
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2)
    a = ca.vertcat(ca.sin(x[0]) * scale + y[0], ca.exp(x[1] * y[1]), x[2] ** 3 - ca.atan2(x[0], y[0]))
    return ca.Function(name, [x, y], [a, ca.dot(x, x) + y[1]], ["x", "y"], ["a", "b"])


def entries(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.so"))


def random_physical_inputs(f: ca.Function, rng: np.random.Generator) -> list[np.ndarray]:
    """Inputs of an exported function at a random physical point.

    States: levitating 37-43 mm below the rails' top plane (pole), within 10 m of the start, angles within
    a few degrees, speeds up to 25 m/s; thrusts up to 400 N (motor) and 12 N (UAV); the default
    parameters, each scaled by 0.95-1.05; wrenches and mass properties of a plausible rigid body.
    """
    p = model_vector(CatapultConfig())
    p = p * rng.uniform(0.95, 1.05, p.size)
    state = np.concatenate([rng.uniform([0, -0.005, -0.043], [10, 0.005, -0.037]), rng.uniform(-0.05, 0.05, 3),
                            rng.uniform([0, -0.5, -0.5, -1, -1, -1], [25, 0.5, 0.5, 1, 1, 1])])
    # the two-body state: the cart's, then the UAV's where the release would put it (release_state), moved off its
    # cradle by a fraction of a millimetre and a few milliradians so that the hook is deflected
    uav = np.array(functions.load("release_state", compiled=False)(state, p)).ravel()
    uav = uav + np.concatenate([rng.uniform(-3e-4, 3e-4, 3), rng.uniform(-3e-3, 3e-3, 3), rng.uniform(-0.05, 0.05, 6)])
    by_name = {
        "x": state, "x2": np.concatenate([state, uav]), "p": p, "nu": state[6:], "wrench": rng.uniform(-50, 50, 6),
        "mass": np.array([30.0, 0.3, -0.2, 0.5, 2.0, 3.0, 4.0, 0.1, -0.05, 0.02]),
    }
    values = []
    for i in range(f.n_in()):
        name = f.name_in(i)
        if name in by_name:
            values.append(by_name[name])
        else:  # u: motor thrust then UAV thrust
            values.append(rng.uniform([0, 0][: f.size1_in(i)], [400, 12][: f.size1_in(i)]))
    return values


# ------------------------------------------------------------------------------- the model functions
@pytest.mark.slow  # 0.5-2 s: default suite budget
@pytest.mark.parametrize("name", functions.FUNCTION_NAMES)
def test_compiled_model_equals_virtual_machine(name: str) -> None:
    """Reference: the SX Function of ``generated/NAME.casadi`` on CasADi's virtual machine; 1e-12 relative
    to each output's largest magnitude (floating-point reordering by the C compiler only)."""
    fast, reference = functions.load(name), functions.load(name, compiled=False)
    assert fast.class_name() == "External" and reference.class_name() == "SXFunction"
    assert fast.name_in() == reference.name_in() and fast.name_out() == reference.name_out()
    rng = np.random.default_rng(20261215)
    for _ in range(20):
        args = random_physical_inputs(reference, rng)
        for got, want in zip(fast.call(args), reference.call(args), strict=True):
            got, want = np.array(got), np.array(want)
            scale = max(1.0, float(np.max(np.abs(want))))
            assert np.all(np.isfinite(want))
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale)


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_compiled_derivatives_equal_casadi_jacobian(tmp_path: Path) -> None:
    """Reference: CasADi's Jacobian of the SX Function on the virtual machine, 1e-12 relative."""
    reference = functions.load("rigid_body_accel", compiled=False)
    (fast,) = compiled.compile_functions([reference], derivatives=True, cache_dir=tmp_path)
    assert fast.class_name() == "External"
    args = random_physical_inputs(reference, np.random.default_rng(7))
    args = [*args, *reference.call(args)]
    jac_fast, jac_ref = fast.jacobian(), reference.jacobian()
    assert jac_fast.class_name() == "External"  # the compiled jac_rigid_body_accel, not a finite difference
    for got, want in zip(jac_fast.call(args), jac_ref.call(args), strict=True):
        want = np.array(want)
        np.testing.assert_allclose(np.array(got), want, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(want))))


def test_batch_equals_pointwise_calls() -> None:
    """Reference: the SX Function called point by point; the batch uses the compiled Function and threads."""
    reference = functions.load("cart_ode", compiled=False)
    rng = np.random.default_rng(3)
    points = [random_physical_inputs(reference, rng) for _ in range(50)]
    states = np.array([pt[0] for pt in points])
    inputs = np.array([pt[1] for pt in points])
    p = model_vector(CatapultConfig())
    (xdot,) = functions.evaluate_batch("cart_ode", states, inputs, p)
    want = np.array([np.array(reference(s, u, p)).ravel() for s, u in zip(states, inputs, strict=True)])
    np.testing.assert_allclose(xdot, want, rtol=0, atol=1e-12 * np.max(np.abs(want)))
    # per-point p as well as a shared one
    (again,) = functions.Batch(functions.load("cart_ode"), 50, threads=2)(states, inputs, np.tile(p, (50, 1)))
    np.testing.assert_array_equal(again, xdot)


def test_batch_in_blocks_with_a_tail(monkeypatch: pytest.MonkeyPatch) -> None:
    """50 points in blocks of 16 (three full blocks and a tail of 2) give the single-block result exactly."""
    rng = np.random.default_rng(11)
    states = np.array([random_physical_inputs(functions.load("cart_ode", compiled=False), rng)[0] for _ in range(50)])
    inputs = rng.uniform(0, 100, (50, 2))
    p = model_vector(CatapultConfig())
    (whole,) = functions.Batch(functions.load("cart_ode"), 50)(states, inputs, p)
    monkeypatch.setattr(functions.Batch, "BLOCK", 16)
    batch = functions.Batch(functions.load("cart_ode"), 50)
    assert batch.block == 16 and sorted(batch._calls) == [2, 16]
    (blocked,) = batch(states, inputs, p)
    np.testing.assert_array_equal(blocked, whole)


def test_batch_rejects_bad_shapes() -> None:
    batch = functions.Batch(functions.load("cart_ode"), 4)
    with pytest.raises(ValueError, match=r"input u of cart_ode: shape \(4, 3\); expected \(4, 2\)"):
        batch(np.zeros((4, 12)), np.zeros((4, 3)), np.zeros(57))
    with pytest.raises(ValueError, match="takes 3 inputs"):
        batch(np.zeros((4, 12)))


def test_load_uncompiled_and_disabled_by_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    assert functions.load("cart_ode", compiled=False).class_name() == "SXFunction"
    monkeypatch.setenv("CATAPULT_COMPILE", "0")
    assert functions.load("cart_ode").class_name() == "SXFunction"
    f = small_function()
    assert compiled.compiled(f, cache_dir=tmp_path) is f
    assert entries(tmp_path) == []


# --------------------------------------------------------------------------------------- the cache
def test_same_function_built_once_changed_function_new_entry(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    first = compiled.compiled(small_function(2.0), cache_dir=tmp_path)
    err = capfd.readouterr().err
    assert "compiling small" in err and "compiled small in" in err  # said on stderr, with the time
    again = compiled.compiled(small_function(2.0), cache_dir=tmp_path)
    assert "compiling" not in capfd.readouterr().err
    assert len(entries(tmp_path)) == 1
    changed = compiled.compiled(small_function(3.0), cache_dir=tmp_path)
    assert "compiling small" in capfd.readouterr().err
    assert len(entries(tmp_path)) == 2
    x, y = [0.3, -0.2, 0.7], [0.5, 1.5]
    # Reference: the SX Functions on the virtual machine.
    for fun, scale in ((first, 2.0), (again, 2.0), (changed, 3.0)):
        assert fun.class_name() == "External"
        for got, want in zip(fun(x, y), small_function(scale)(x, y), strict=True):
            np.testing.assert_allclose(np.array(got), np.array(want), rtol=1e-14, atol=0)


def test_other_flags_and_derivatives_get_other_entries(tmp_path: Path) -> None:
    compiled.compiled(small_function(), cache_dir=tmp_path, flags=["-O0"])
    compiled.compiled(small_function(), cache_dir=tmp_path, flags=["-O1"])
    compiled.compiled(small_function(), cache_dir=tmp_path, flags=["-O1"], derivatives=True)
    records = [json.loads(p.with_suffix(".json").read_text()) for p in entries(tmp_path)]
    assert len(records) == 3
    assert sorted(r["compiler"].split()[-1] for r in records) == ["-O0", "-O1", "-O1"]
    assert all(r["casadi"] == ca.__version__ for r in records)


@pytest.mark.parametrize("damage", ["truncate", "overwrite", "record", "delete_record"])
def test_corrupted_entry_is_rebuilt(tmp_path: Path, capfd: pytest.CaptureFixture, damage: str) -> None:
    compiled.compiled(small_function(), cache_dir=tmp_path)
    (so,) = entries(tmp_path)
    record = so.with_suffix(".json")
    if damage == "truncate":
        so.write_bytes(so.read_bytes()[: so.stat().st_size // 3])
    elif damage == "overwrite":
        data = bytearray(so.read_bytes())
        data[len(data) // 2: len(data) // 2 + 64] = b"\0" * 64  # same size, other content
        so.write_bytes(bytes(data))
    elif damage == "record":
        record.write_text("{not json")
    else:
        record.unlink()
    capfd.readouterr()
    fun = compiled.compiled(small_function(), cache_dir=tmp_path)
    assert "compiling small" in capfd.readouterr().err
    meta = json.loads(record.read_text())
    assert meta["size"] == so.stat().st_size
    got, want = fun([0.1, 0.2, 0.3], [0.4, 0.5]), small_function()([0.1, 0.2, 0.3], [0.4, 0.5])
    np.testing.assert_allclose(np.array(got[0]), np.array(want[0]), rtol=1e-14)


_CONCURRENT = """
import sys, time
import numpy as np
import casadi as ca
from catapult.runtime import compiled
sys.path.insert(0, {tests!r})
from test_compiled import big_function
start = float(sys.argv[1])
while time.time() < start:
    time.sleep(0.001)
(f,) = compiled.compile_functions([big_function()], cache_dir=sys.argv[2])
x = np.linspace(0.1, 0.9, 40)
ref = big_function()(x)
assert f.class_name() == "External", f.class_name()
assert np.max(np.abs(np.array(f(x)) - np.array(ref))) <= 1e-12 * np.max(np.abs(np.array(ref)))
print("ok")
"""


def big_function() -> ca.Function:
    """A Function that takes a noticeable time to compile (a few tenths of a second), for the race."""
    x = ca.SX.sym("x", 40)
    out = x
    for k in range(30):
        out = ca.sin(out * (1 + 0.01 * k)) + ca.cos(ca.vertcat(out[1:], out[0]))
    return ca.Function("big", [x], [out])


@pytest.mark.slow
def test_two_processes_building_the_same_entry_both_succeed(tmp_path: Path) -> None:
    import time

    script = tmp_path / "build.py"
    script.write_text(_CONCURRENT.format(tests=str(ROOT / "tests")))
    cache = tmp_path / "cache"
    start = f"{time.time() + 1.5:.3f}"
    procs = [subprocess.Popen([sys.executable, str(script), start, str(cache)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=120) for p in procs]
    for proc, (out, err) in zip(procs, outs, strict=True):
        assert proc.returncode == 0, err
        assert out.strip() == "ok"
    (so,) = entries(cache)
    meta = json.loads(so.with_suffix(".json").read_text())
    assert meta["size"] == so.stat().st_size
    # One of them built it; the other waited for the lock and loaded the finished entry.
    assert sum("compiling big" in err for _, err in outs) == 1


def test_unwritable_cache_folder_still_compiles_with_one_warning(tmp_path: Path) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    folder = blocker / "cache"  # cannot be created, whoever runs the tests (root included)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = compiled.compiled(small_function(2.0), cache_dir=folder)
        second = compiled.compiled(small_function(3.0), cache_dir=folder)
    messages = [str(w.message) for w in caught if issubclass(w.category, compiled.CompileWarning)]
    assert len(messages) == 1 and "not writable" in messages[0] and str(folder) in messages[0]
    assert first.class_name() == second.class_name() == "External"
    np.testing.assert_allclose(np.array(second([0.1, 0.2, 0.3], [0.4, 0.5])[0]),
                               np.array(small_function(3.0)([0.1, 0.2, 0.3], [0.4, 0.5])[0]), rtol=1e-14)


def test_read_only_cache_folder_loads_its_entries(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    compiled.compiled(small_function(), cache_dir=tmp_path)
    tmp_path.chmod(0o555)
    try:
        capfd.readouterr()
        with warnings.catch_warnings():
            warnings.simplefilter("error", compiled.CompileWarning)
            fun = compiled.compiled(small_function(), cache_dir=tmp_path)
        assert fun.class_name() == "External"
        assert "compiling" not in capfd.readouterr().err
    finally:
        tmp_path.chmod(0o755)


# ------------------------------------------------------------------------------------- no compiler
def _vm_with_one_warning(tmp_path: Path) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        funs = [compiled.compiled(small_function(s), cache_dir=tmp_path) for s in (2.0, 3.0)]
        lib = compiled.compile_c_source(functions.generated_dir() / "c" / "catapult_model.c", ["cart_ode"],
                                        lambda: [functions.load("cart_ode", compiled=False)], cache_dir=tmp_path)
    found = [w for w in caught if issubclass(w.category, compiled.CompileWarning)]
    assert len(found) == 1, [str(w.message) for w in found]
    assert "virtual machine" in str(found[0].message)
    assert [f.class_name() for f in funs + lib] == ["SXFunction"] * 3
    assert entries(tmp_path) == []


def test_cc_pointing_nowhere_falls_back_with_one_warning(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    _vm_with_one_warning(tmp_path)


def test_no_compiler_on_path_falls_back_with_one_warning(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CC", raising=False)
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    _vm_with_one_warning(tmp_path)


def test_failing_compiler_falls_back_with_one_warning(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CC", "false")  # exists, exits 1
    _vm_with_one_warning(tmp_path)


def test_a_bad_flag_is_reported_as_the_flag_not_as_a_missing_compiler(tmp_path: Path,
                                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    # gcc is there and works; the flag is what it refuses: the warning must point at CATAPULT_CFLAGS.
    monkeypatch.setenv("CATAPULT_CFLAGS", "-fno-such-option-anywhere")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        (fn,) = compiled.compile_functions([small_function(2.0)], cache_dir=tmp_path)
    found = [str(w.message) for w in caught if issubclass(w.category, compiled.CompileWarning)]
    assert len(found) == 1 and "CATAPULT_CFLAGS" in found[0] and "install a C compiler" not in found[0], found
    assert fn.class_name() == "SXFunction"


# ------------------------------------------------------------------------------------ the simulator
def _launch(compiled_: bool):
    from catapult.simulate import SimulationOptions, simulate_launch

    return simulate_launch(options=SimulationOptions(compiled=compiled_))


@pytest.mark.slow  # about 3 s (every segment built twice, compiled and on the virtual machine); CI runs it
def test_simulated_launch_same_with_and_without_compilation() -> None:
    """Reference: the same launch on CasADi's virtual machine. Same integrator, tolerances and steps; the
    compiled C differs by floating-point rounding only, so the release (located to 1e-9 s) and every sample
    agree far inside the integrator's own tolerance (rtol 1e-8)."""
    fast, slow = _launch(True), _launch(False)
    assert fast.attached.runs[0].model.integrator.compiled
    assert not slow.attached.runs[0].model.integrator.compiled
    for key in ("release_time_s", "release_speed_mps", "release_position_m", "peak_accel_g", "min_gap_m"):
        assert fast.summary[key] == pytest.approx(slow.summary[key], rel=1e-9, abs=1e-12), key
    np.testing.assert_array_equal(fast.attached.t, slow.attached.t)
    np.testing.assert_allclose(fast.attached.x, slow.attached.x, rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_launch_without_compiler_in_a_fresh_process(tmp_path: Path) -> None:
    """``CC`` pointing nowhere, an empty cache: the CLI still simulates (exit 0) on the virtual machine,
    with exactly one CompileWarning, and releases at the speed of the compiled in-process run."""
    env = {**os.environ, "CC": str(tmp_path / "no-cc"), "CATAPULT_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-m", "catapult.cli", "simulate", "--json"], capture_output=True,
                          text=True, env=env, timeout=300, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("CompileWarning") == 1, done.stderr
    assert "compiling" not in done.stderr
    summary = json.loads(done.stdout)
    assert summary["release_speed_mps"] == pytest.approx(_launch(True).summary["release_speed_mps"], rel=1e-9)


# ------------------------------------------------------------------------------------------- the CLI
@pytest.mark.slow
def test_no_compile_flag_compiles_nothing(tmp_path: Path) -> None:
    """``--no-compile`` after the command: exit 0, no build, no warning, an empty cache folder."""
    cache = tmp_path / "cache"
    env = {**os.environ, "CATAPULT_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, "-m", "catapult.cli", "simulate", "--json", "--no-compile"],
                          capture_output=True, text=True, env=env, timeout=300, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr
    assert "compiling" not in done.stderr and "CompileWarning" not in done.stderr
    assert not cache.exists() or list(cache.iterdir()) == []
    assert json.loads(done.stdout)["released"] is True


def test_derive_prebuild_reports_the_model_library(capsys: pytest.CaptureFixture) -> None:
    from catapult.cli.derive import prebuild_model_library

    prebuild_model_library()
    assert f"Compiled model library ready in {compiled.cache_folder()}" in capsys.readouterr().out


def test_lazy_functions_are_built_only_when_their_library_is_missing(tmp_path: Path) -> None:
    """``compile_many`` with ``functions`` a callable and a ``key_payload`` (how the optimiser's stage
    libraries are keyed): the first call builds (calling it once), a second call with the same payload loads the
    entry without calling it, another payload gets another entry. Reference values: the SX Function itself."""
    calls = []

    def make(scale: float):
        def build():
            calls.append(scale)
            return [small_function(scale)]
        return build

    job = {"names": ["small"], "cache_dir": tmp_path, "compiled": True}
    (first,) = compiled.compile_many([dict(job, functions=make(2.0), key_payload=["two"])])
    (again,) = compiled.compile_many([dict(job, functions=make(2.0), key_payload=["two"])])
    (other,) = compiled.compile_many([dict(job, functions=make(3.0), key_payload=["three"])])
    assert calls == [2.0, 3.0]
    assert len(entries(tmp_path)) == 2
    x, y = [0.3, -0.2, 0.5], [0.7, 1.1]
    for loaded, scale in ((first[0], 2.0), (again[0], 2.0), (other[0], 3.0)):
        assert loaded.class_name() == "External"
        for a, b in zip(loaded(x, y), small_function(scale)(x, y), strict=True):
            assert np.allclose(np.array(a), np.array(b), rtol=1e-14, atol=0.0)
    with pytest.raises(ValueError, match="names and key_payload"):
        compiled.compile_many([{"functions": make(2.0), "cache_dir": tmp_path}])


def test_lazy_functions_of_one_payload_but_other_names_get_their_own_library(tmp_path: Path) -> None:
    """The key of a lazy job holds the Functions' names as well as its payload: the same payload (the same
    expressions) under another name is another library, whose symbol is that name. Reference: the SX Function."""
    job = {"cache_dir": tmp_path, "compiled": True, "key_payload": ["same expressions"]}
    (first,) = compiled.compile_many([dict(job, names=["small"], functions=lambda: [small_function(2.0)])])
    (renamed,) = compiled.compile_many([dict(job, names=["other"],
                                             functions=lambda: [small_function(2.0, name="other")])])
    assert len(entries(tmp_path)) == 2
    assert [f.name() for f in first + renamed] == ["small", "other"]
    x, y = [0.3, -0.2, 0.5], [0.7, 1.1]
    for loaded in (first[0], renamed[0]):
        assert loaded.class_name() == "External"
        assert np.allclose(np.array(loaded(x, y)[0]), np.array(small_function(2.0)(x, y)[0]), rtol=1e-14, atol=0)


def test_several_libraries_are_built_concurrently_and_all_load(tmp_path: Path) -> None:
    """Three missing entries at once (two compiler processes on this machine): each loads and equals its SX
    Function (reference) to 1e-14."""
    jobs = [{"functions": [small_function(s, name=f"small{i}")], "cache_dir": tmp_path}
            for i, s in enumerate((1.0, 2.0, 3.0))]
    loaded = compiled.compile_many(jobs)
    assert len(entries(tmp_path)) == 3
    x, y = [0.3, -0.2, 0.5], [0.7, 1.1]
    for (fn,), s in zip(loaded, (1.0, 2.0, 3.0), strict=True):
        assert fn.class_name() == "External"
        assert np.allclose(np.array(fn(x, y)[0]), np.array(small_function(s)(x, y)[0]), rtol=1e-14, atol=0.0)


def test_an_edited_shipped_c_is_refused_not_compiled(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The shipped C is the model: one changed byte must not become a silently different cart_ode. Reference: the
    # SHA-256 that catapult derive recorded in MANIFEST.json.
    import shutil

    from catapult.errors import ArtifactError

    copy = tmp_path / "generated"
    shutil.copytree(functions.generated_dir(), copy)
    monkeypatch.setattr(functions, "generated_dir", lambda: copy)
    functions.manifest.cache_clear()
    try:
        source = copy / "c" / "catapult_model.c"
        text = source.read_text()
        source.write_text(text.replace("catapult_cart_ode(", "catapult_cart_ode (", 1))
        with pytest.raises(ArtifactError, match=r"catapult_model\.c differs from what catapult derive wrote"):
            functions.load_library(cache_dir=str(tmp_path / "cache"))
    finally:
        functions.manifest.cache_clear()
