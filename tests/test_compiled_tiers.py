"""Quick first builds (catapult.runtime.compiled, "Quick first builds"): the quick library serves at once, the
optimised one is built in the background when the process ends, and a later process loads it.

References: the values of the loaded Functions against the same Functions on CasADi's virtual machine (exact
arithmetic of a polynomial: equal to 1e-15); the cache entries by their keys (the key of a library with given
flags is the one :func:`~catapult.runtime.compiled.compile_many` makes for those flags: a plan without quick
flags); the environment variable's values and the error for another one.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from catapult.runtime import compiled

ROOT = Path(__file__).resolve().parents[1]


def _function(name: str = "tier_poly") -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [ca.vertcat(x[0] ** 3 - 2 * x[1] * x[2], x[1] ** 2 + 0.5)])


def _job(folder: Path, **extra) -> dict:
    return dict(functions=[_function()], compiled=True, cache_dir=folder, flags=("-O1",), quick_flags=("-O0",),
                label="the test polynomial", **extra)


def _key(folder: Path, flags: tuple[str, ...]) -> str:
    return compiled._plan(functions=[_function()], compiled=True, cache_dir=folder, flags=flags).key


def _check(fn: ca.Function) -> None:
    x = np.array([0.3, -1.2, 2.5])
    np.testing.assert_allclose(np.array(fn(x)).ravel(), np.array(_function()(x)).ravel(), rtol=1e-15, atol=0)


def test_never_builds_the_quick_library_only(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("CATAPULT_OPTIMISED_BUILD", "never")
    [[fn]] = compiled.compile_many([_job(tmp_path)])
    _check(fn)
    assert (tmp_path / f"{_key(tmp_path, ('-O0',))}.so").is_file()
    assert not (tmp_path / f"{_key(tmp_path, ('-O1',))}.so").exists()
    assert not list(tmp_path.glob("*.pending.c")) and not compiled._BACKGROUND


def test_now_builds_the_optimised_library_only(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("CATAPULT_OPTIMISED_BUILD", "now")
    [[fn]] = compiled.compile_many([_job(tmp_path)])
    _check(fn)
    assert (tmp_path / f"{_key(tmp_path, ('-O1',))}.so").is_file()
    assert not (tmp_path / f"{_key(tmp_path, ('-O0',))}.so").exists()


def test_another_mode_is_refused_naming_the_variable(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("CATAPULT_OPTIMISED_BUILD", "later")
    with pytest.raises(ValueError, match="CATAPULT_OPTIMISED_BUILD = 'later': expected one of background, now, never"):
        compiled.compile_many([_job(tmp_path)])


@pytest.mark.slow  # two interpreters, four small builds (about 3 s)
def test_background_builds_the_optimised_library_after_the_process_ends(tmp_path: Path) -> None:
    script = (
        "import sys, json; sys.path.insert(0, sys.argv[2]); sys.path.insert(0, sys.argv[3])\n"
        "from pathlib import Path\n"
        "from test_compiled_tiers import _job, _function\n"
        "from catapult.runtime import compiled\n"
        "[[fn]] = compiled.compile_many([_job(Path(sys.argv[1]))])\n"
        "print(json.dumps(float(fn([0.3, -1.2, 2.5])[0])))\n"
    )
    env = {**os.environ, "CATAPULT_OPTIMISED_BUILD": "background"}
    args = [sys.executable, "-c", script, str(tmp_path), str(ROOT / "tests"), str(ROOT)]
    first = subprocess.run(args, env=env, capture_output=True, text=True, timeout=120, check=True)
    assert json.loads(first.stdout) == pytest.approx(float(_function()([0.3, -1.2, 2.5])[0]), rel=1e-15)
    assert "(quick build)" in first.stderr and "follows in the background when this run ends" in first.stderr
    optimised = tmp_path / f"{_key(tmp_path, ('-O1',))}.so"
    deadline = time.monotonic() + 60
    while not (optimised.is_file() and not list(tmp_path.glob("*.pending.c"))) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert optimised.is_file(), (tmp_path / "background.log").read_text()
    assert not list(tmp_path.glob("*.pending.c"))  # the background process removed its source
    second = subprocess.run(args, env=env, capture_output=True, text=True, timeout=120, check=True)
    assert "compiling" not in second.stderr and "background" not in second.stderr  # the optimised one is loaded
    assert json.loads(second.stdout) == json.loads(first.stdout)
