"""The numeric layer runs without SymPy (DESIGN.md: ``catapult/`` never imports SymPy at run time).

The checks run in a fresh interpreter whose import system refuses ``sympy`` and the derivation layer (a
meta-path finder installed before anything else is imported, which also records every attempt, so that a
module that catches the ImportError and carries on is caught too). A refused module never enters
``sys.modules``, so every later attempt reaches the finder again: one interpreter that imports every module
in turn attributes each attempt to the module whose code made it (the innermost ``catapult`` frame on the
stack), as forty fresh interpreters would, in a fraction of the time. The modules checked are the base
modules plus every module found under ``catapult/`` when the tests are collected.
"""

from __future__ import annotations

import functools
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "catapult"
#: Always checked, whether or not discovery finds them (so the list can never be empty).
BASE_MODULES = ("catapult", "catapult.functions", "catapult.parameters", "catapult.equilibrium",
                "catapult.profiles")

BLOCKER = textwrap.dedent(
    """
    import sys

    class BlockLayers:
        \"\"\"Meta-path finder that refuses sympy and derivation and records who tried.\"\"\"

        attempts = []
        importing = None

        def find_spec(self, name, path=None, target=None):
            top = name.split(".")[0]
            if top in ("sympy", "derivation"):
                # Attribute the attempt to the innermost catapult module executing (the one whose code has
                # the import statement), else to the module being imported.
                frame, by = sys._getframe(1), None
                while frame is not None and by is None:
                    caller = frame.f_globals.get("__name__", "")
                    if caller == "catapult" or caller.startswith("catapult."):
                        by = caller
                    frame = frame.f_back
                self.attempts.append({"module": by or self.importing, "name": name})
                raise ImportError(f"{name} is blocked: catapult must run without SymPy and the derivation")
            return None

    BLOCKER = BlockLayers()
    sys.meta_path.insert(0, BLOCKER)
    assert "sympy" not in sys.modules and "derivation" not in sys.modules
    """
)
EPILOGUE = textwrap.dedent(
    """
    import json
    loaded = sorted(n for n in sys.modules if n.split(".")[0] in ("sympy", "derivation"))
    print(json.dumps({"loaded": loaded, "attempts": BLOCKER.attempts, "result": RESULT}))
    """
)


def discovered_modules() -> list[str]:
    """Importable modules under ``catapult/``: ``*.py`` files in folders that are packages (``__init__.py``)."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT)
        if "__pycache__" in rel.parts:
            continue
        folders = [ROOT.joinpath(*rel.parts[:k]) for k in range(1, len(rel.parts))]
        if not all((folder / "__init__.py").is_file() for folder in folders):
            continue  # a folder still being written, not yet a package
        parts = list(rel.with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names.append(".".join(parts))
    return names


MODULES = sorted(set(BASE_MODULES) | set(discovered_modules()))


def run_without_sympy(body: str) -> dict:
    """Run ``body`` (which sets ``RESULT``) in a fresh interpreter with SymPy and the derivation blocked.

    Parameters
    ----------
    body : str
        Python source; it must assign a JSON-serialisable ``RESULT``; it may set ``BLOCKER.importing`` to the
        name of the module it is importing, so that attempts are attributed to it.

    Returns
    -------
    dict
        ``loaded`` (blocked modules that got into ``sys.modules`` anyway: must be empty), ``attempts`` (the
        refused imports, each with the module being imported) and ``result``.
    """
    script = BLOCKER + textwrap.dedent(body) + EPILOGUE
    completed = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True,
                               timeout=120, check=False)
    assert completed.returncode == 0, f"exit {completed.returncode}:\n{completed.stderr[-4000:]}"
    return json.loads(completed.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def every_module_imported() -> dict:
    """One interpreter imports every module of ``catapult`` in turn, SymPy and the derivation blocked."""
    return run_without_sympy(f"""
        import importlib
        errors = {{}}
        for module in {MODULES!r}:
            BLOCKER.importing = module
            try:
                importlib.import_module(module)
            except ImportError as exc:
                errors[module] = str(exc)
        RESULT = errors
    """)


def test_base_modules_are_discovered() -> None:
    assert set(BASE_MODULES) <= set(MODULES)
    assert all(name == "catapult" or name.startswith("catapult.") for name in MODULES)


@pytest.mark.parametrize("module", MODULES)
def test_module_imports_without_sympy(module: str, every_module_imported: dict) -> None:
    report = every_module_imported
    assert report["loaded"] == []
    tried = [a["name"] for a in report["attempts"] if a["module"] == module]
    assert tried == [], f"{module} tried to import {tried}"
    assert module not in report["result"], f"{module} failed to import: {report['result'].get(module)}"


def test_functions_load_and_evaluate_without_sympy() -> None:
    report = run_without_sympy("""
        import numpy as np
        from catapult import functions
        from catapult.equilibrium import static_equilibrium
        from catapult.parameters import CatapultConfig, model_vector

        loaded = {name: functions.load(name).name() for name in functions.FUNCTION_NAMES}
        p = model_vector(CatapultConfig())
        cart_ode = functions.load("cart_ode")
        eq = static_equilibrium(cart_ode, p)
        xdot = np.array(cart_ode(eq.state, np.zeros(2), p)).ravel()
        RESULT = {"loaded": loaded, "xdot": xdot.tolist(), "z_f": float(eq.state[2])}
    """)
    assert report["attempts"] == [] and report["loaded"] == []
    from catapult.functions import FUNCTION_NAMES

    assert report["result"]["loaded"] == {name: name for name in FUNCTION_NAMES}
    xdot = report["result"]["xdot"]
    # At rest in the static equilibrium of a level base with the motor off, nothing moves: every state
    # derivative vanishes (velocities are zero; heave, roll and pitch accelerations to the solver's 1e-12
    # tolerance; the surge, sway and yaw accelerations by the symmetry of the default cart).
    assert len(xdot) == 12 and max(abs(v) for v in xdot) < 1e-9
    assert -0.1 < report["result"]["z_f"] < 0.0  # levitating above the rail plane (z down)


def test_the_blocker_refuses_and_records_sympy() -> None:
    # The harness itself: an import of SymPy that is caught and ignored is still recorded, with its module.
    report = run_without_sympy("""
        BLOCKER.importing = "probe"
        try:
            import sympy  # noqa: F401
        except ImportError as exc:
            RESULT = str(exc)
    """)
    assert report["attempts"] == [{"module": "probe", "name": "sympy"}] and report["loaded"] == []
    assert "blocked" in report["result"]


# --------------------------------------------------------------------------- contract <- derivation -> catapult
DERIVATION_MODULES = sorted(f"derivation.{p.stem}" for p in (ROOT / "derivation").glob("*.py") if p.stem != "__init__")
CONTRACT_MODULES = sorted(f"contract.{p.stem}" for p in (ROOT / "contract").glob("*.py") if p.stem != "__init__")


_REFUSING = textwrap.dedent(
    """
    import importlib, json, sys

    FAMILY, BLOCKED, MODULES = sys.argv[1], set(sys.argv[2].split(",")), sys.argv[3].split(",")

    class Refuse:
        attempts = []
        importing = None

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                frame, by = sys._getframe(1), None
                while frame is not None and by is None:
                    caller = frame.f_globals.get("__name__", "")
                    if caller == FAMILY or caller.startswith(FAMILY + "."):
                        by = caller
                    frame = frame.f_back
                self.attempts.append([by or self.importing, name])
                raise ImportError(f"{name} is blocked")
            return None

    REFUSE = Refuse()
    sys.meta_path.insert(0, REFUSE)
    errors = {}
    for module in MODULES:
        REFUSE.importing = module
        try:
            importlib.import_module(module)
        except ImportError as exc:
            errors[module] = str(exc)
    loaded = sorted(n for n in sys.modules if n.split(".")[0] in BLOCKED)
    print(json.dumps({"attempts": REFUSE.attempts, "errors": errors, "loaded": loaded}))
    """
)


@functools.cache
def _imports_refused(family: str, blocked: tuple[str, ...], modules: tuple[str, ...]) -> dict:
    """Import ``modules`` (of the package ``family``) in turn in one fresh interpreter that refuses ``blocked``.

    The same technique as :func:`run_without_sympy`: a refused package never enters ``sys.modules``, so every
    attempt reaches the finder and is attributed to the innermost ``family`` module on the stack.
    """
    completed = subprocess.run([sys.executable, "-c", _REFUSING, family, ",".join(blocked), ",".join(modules)],
                               cwd=ROOT, capture_output=True, text=True, timeout=120, check=False)
    assert completed.returncode == 0, completed.stderr[-4000:]
    return json.loads(completed.stdout.strip().splitlines()[-1])


def _refused_for(module: str, report: dict) -> list[str]:
    assert report["loaded"] == [], report["loaded"]
    assert module not in report["errors"], report["errors"].get(module)
    return [name for by, name in report["attempts"] if by == module]


@pytest.mark.parametrize("module", DERIVATION_MODULES)
def test_derivation_does_not_import_the_numeric_layer(module: str) -> None:
    report = _imports_refused("derivation", ("catapult",), tuple(DERIVATION_MODULES))
    assert _refused_for(module, report) == [], f"{module} tried to import the numeric layer"


#: What the contract must not import: third-party packages and either layer.
_NOT_FOR_THE_CONTRACT = ("numpy", "sympy", "casadi", "matplotlib", "tomli_w", "catapult", "derivation")


@pytest.mark.parametrize("module", ["contract", *CONTRACT_MODULES])
def test_contract_needs_only_the_standard_library(module: str) -> None:
    report = _imports_refused("contract", _NOT_FOR_THE_CONTRACT, ("contract", *CONTRACT_MODULES))
    tried = _refused_for(module, report)
    assert tried == [], f"{module} imported {sorted(set(tried))}"


def test_catapult_reaches_the_derivation_only_through_its_entry_point() -> None:
    # Static: every import of ``derivation`` anywhere in catapult/ names derivation.command (ast, not text).
    import ast

    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else [])
            found += [(path.relative_to(ROOT).as_posix(), n) for n in names if n.split(".")[0] == "derivation"]
    assert found, "catapult derive must reach the derivation somewhere"
    assert {n for _, n in found} == {"derivation.command"}, found
