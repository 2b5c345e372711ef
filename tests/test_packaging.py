"""The wheel: built from the sources, installed (not editable) into a fresh virtual environment, and run.

A copy of the source tree is built with ``pip wheel --no-build-isolation`` (setuptools from the test
environment, nothing downloaded) and installed with ``pip --python`` into a new venv that has no pip of its
own. The new venv sees the test environment's site-packages through a ``.pth`` line, for casadi, numpy and
the rest; a path added that way is not a site directory, so the editable install's finder there is not
activated and ``catapult`` is imported from the wheel only (checked below). The commands run from an empty
working directory, so nothing can be imported from the checkout.

Expected values come from the source tree (every module and data file must be in the wheel) and from the
exit codes of :class:`catapult.errors.ExitCode`.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Not part of the distribution (never copied to the build folder).
_NOT_SHIPPED = {".venv", ".git", "out", "build", "tests", "benchmarks", "notebooks", ".pytest_cache", ".ruff_cache",
                ".hypothesis", "__pycache__"}
#: Folders that the build itself or a C build leaves beside the sources.
_IGNORE = shutil.ignore_patterns(*_NOT_SHIPPED, "*.egg-info", "*.o", "*.a", "*.so")

#: Every case here builds the wheel and installs it into a fresh virtual environment (about 12 s once):
#: run with the slow tests (make test-slow, CI).
pytestmark = pytest.mark.slow


def _run(args: list[str], cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV"}}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False)


def _shipped_sources() -> set[str]:
    """Every file of the source tree that belongs in the wheel, as its path inside the wheel."""
    expected: set[str] = set()
    top_packages = [d for d in ROOT.iterdir()
                    if d.is_dir() and d.name not in _NOT_SHIPPED and (d / "__init__.py").is_file()]
    for package in top_packages:
        for path in package.rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix not in {".pyc", ".o", ".so"}:
                expected.add(path.relative_to(ROOT).as_posix())
    generated = ROOT / "generated"
    for path in generated.rglob("*"):
        rel = path.relative_to(generated)
        if path.is_file() and rel.parts[:2] != ("c", "build") and "__pycache__" not in rel.parts:
            expected.add(f"catapult/generated/{rel.as_posix()}")
    return expected


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path | str]:
    """Build the wheel from a copy of the sources and install it into a fresh venv; returns the paths (and the
    build's output, ``"build_log"``)."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    shutil.copytree(ROOT, src, ignore=_IGNORE)
    dist = base / "dist"
    # Not --quiet: the build backend's warnings are kept for test_the_build_prints_no_warning.
    build = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                  "--wheel-dir", str(dist), str(src)], cwd=base, timeout=300)
    assert build.returncode == 0, build.stderr
    wheels = list(dist.glob("catapult_cart-*.whl"))
    assert len(wheels) == 1, wheels
    venv = base / "venv"
    made = _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=base)
    assert made.returncode == 0, made.stderr
    python = venv / "bin" / "python"
    purelib = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                        cwd=base).stdout.strip())
    (purelib / "_test_environment.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index",
                    "--quiet", str(wheels[0])], cwd=base, timeout=300)
    assert install.returncode == 0, install.stderr
    work = base / "work"
    work.mkdir()
    return {"wheel": wheels[0], "python": python, "catapult": venv / "bin" / "catapult", "purelib": purelib,
            "work": work, "build_log": build.stdout + build.stderr}


def _files(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


def test_wheel_holds_every_package_and_data_file(installed: dict[str, Path]) -> None:
    with zipfile.ZipFile(installed["wheel"]) as wheel:
        names = set(wheel.namelist())
    missing = sorted(_shipped_sources() - names)
    assert not missing, f"not in the wheel: {missing}"


def test_the_wheel_holds_exactly_the_two_top_level_packages(installed: dict[str, Path]) -> None:
    # catapult (with catapult.contract, catapult.generated, ...) and the SymPy derivation; nothing else at the
    # top level (the contract was a top-level package "contract" once; now it is catapult/contract).
    with zipfile.ZipFile(installed["wheel"]) as wheel:
        tops = {name.split("/")[0] for name in wheel.namelist() if not name.split("/")[0].endswith(".dist-info")}
        names = set(wheel.namelist())
    assert tops == {"catapult", "derivation"}, tops
    assert "catapult/contract/__init__.py" in names and "derivation/templates/main.c.in" in names


def test_the_build_prints_no_warning(installed: dict[str, Path]) -> None:
    # setuptools warns (a BuildBackendWarning of some 40 lines) about a folder of data files that is importable
    # but not listed as a package; derivation.templates is listed, with its *.in files as package data.
    log = str(installed["build_log"])
    assert "Successfully built catapult-cart" in log, log
    assert "Warning" not in log and "warning:" not in log.lower(), log


def test_catapult_is_imported_from_the_wheel(installed: dict[str, Path]) -> None:
    code = ("import catapult, derivation, catapult.runtime.functions as f; print(catapult.__file__); "
            "print(f.generated_dir())")
    done = _run([str(installed["python"]), "-c", code], cwd=installed["work"])
    assert done.returncode == 0, done.stderr
    module, generated = done.stdout.split()
    purelib = installed["purelib"].resolve()
    assert Path(module).resolve().is_relative_to(purelib), module
    assert Path(generated).resolve() == purelib / "catapult" / "generated"


#: The commands run from the wheel, all at once (2 cores; each mostly waits on its own import and solve).
_COMMANDS: dict[str, list[str]] = {
    "help": ["--help"],
    "version": ["--version"],
    "simulate": ["simulate", "--json"],
    "optimize": ["optimize", "--json", "-N", "20", "--no-figures", "--out", "{work}/optimize-out"],
    "check": ["derive", "--check"],
    "derive": ["derive"],
}


@pytest.fixture(scope="module")
def runs(installed: dict[str, Path]) -> dict[str, subprocess.CompletedProcess[str]]:
    """Every command of :data:`_COMMANDS`, each from its own empty working directory; and what site-packages
    held before (``"site-packages"``)."""
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV"}}
    env["MPLBACKEND"] = "Agg"
    before = _files(installed["purelib"])
    started = {}
    for name, args in _COMMANDS.items():
        work = installed["work"] / name
        work.mkdir()
        argv = [str(installed["catapult"]), *(a.format(work=work) for a in args)]
        started[name] = (argv, subprocess.Popen(argv, cwd=work, env=env, stdout=subprocess.PIPE,
                                                stderr=subprocess.PIPE, text=True))
    done = {}
    for name, (argv, proc) in started.items():
        out, err = proc.communicate(timeout=300)
        done[name] = subprocess.CompletedProcess(argv, proc.returncode, out, err)
    done["site-packages"] = before  # type: ignore[assignment]
    return done


def test_help_lists_every_subcommand(runs: dict) -> None:
    assert runs["help"].returncode == 0, runs["help"].stderr
    for command in ("derive", "simulate", "optimize", "demo"):
        assert command in runs["help"].stdout
    assert runs["version"].returncode == 0 and runs["version"].stdout.startswith("catapult "), runs["version"].stderr


def test_simulate_json_runs_from_the_wheel_and_writes_nothing(installed: dict[str, Path], runs: dict) -> None:
    done = runs["simulate"]
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["released"] is True
    # sqrt(2 L a) for the default 8 m powered section at 14.7 m/s^2 (section 8's constant acceleration).
    assert summary["release_speed_mps"] == pytest.approx((2 * 8.0 * 14.7) ** 0.5, rel=1e-6)
    assert _files(installed["work"] / "simulate") == set(), "simulate --json without --out must write nothing"


def test_optimize_json_runs_from_the_wheel(installed: dict[str, Path], runs: dict) -> None:
    done = runs["optimize"]
    assert done.returncode == 0, done.stderr
    reply = json.loads(done.stdout)
    assert reply["success"] is True
    assert (installed["work"] / "optimize" / "optimize-out" / "profile.json").is_file()


def test_derive_check_passes_on_the_installed_artifacts(installed: dict[str, Path], runs: dict) -> None:
    done = runs["check"]
    assert done.returncode == 0, done.stdout + done.stderr
    assert str(installed["purelib"] / "catapult" / "generated") in done.stdout


def test_derive_never_writes_into_site_packages(installed: dict[str, Path], runs: dict) -> None:
    done = runs["derive"]
    assert done.returncode == 2, done.stdout + done.stderr
    assert "--out" in done.stderr
    assert _files(installed["purelib"]) - runs["site-packages"] == set()
