"""The numeric layer runs without SymPy (``catapult/`` never imports SymPy at run time).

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
BASE_MODULES = ("catapult", "catapult.runtime.functions", "catapult.model.parameters", "catapult.model.equilibrium",
                "catapult.model.profiles")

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
        if "__pycache__" in rel.parts or rel.stem == "__main__":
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


@pytest.mark.slow  # a fresh interpreter loading and evaluating the model
def test_functions_load_and_evaluate_without_sympy() -> None:
    report = run_without_sympy("""
        import numpy as np
        from catapult.runtime import functions
        from catapult.model.equilibrium import static_equilibrium
        from catapult.model.parameters import CatapultConfig, model_vector

        loaded = {name: functions.load(name).name() for name in functions.FUNCTION_NAMES}
        p = model_vector(CatapultConfig())
        cart_ode = functions.load("cart_ode")
        eq = static_equilibrium(cart_ode, p)
        xdot = np.array(cart_ode(eq.state, np.zeros(2), p)).ravel()
        RESULT = {"loaded": loaded, "xdot": xdot.tolist(), "z_f": float(eq.state[2])}
    """)
    assert report["attempts"] == [] and report["loaded"] == []
    from catapult.runtime.functions import FUNCTION_NAMES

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
CONTRACT_MODULES = sorted(f"catapult.contract.{p.stem}" for p in (PACKAGE / "contract").glob("*.py")
                          if p.stem != "__init__")
#: What the derivation and the contract may import of ``catapult``: the package itself (its ``__init__`` needs only
#: the standard library) and the contract; a trailing ``.*`` allows the sub-modules too.
_CONTRACT_ONLY = ("catapult", "catapult._moved", "catapult.contract.*")


_REFUSING = textwrap.dedent(
    """
    import importlib, json, sys

    FAMILY, BLOCKED, ALLOWED, MODULES = (sys.argv[1], sys.argv[2].split(","), sys.argv[3].split(","),
                                         sys.argv[4].split(","))

    def refused(name):
        allowed = any(name == a[:-2] or name.startswith(a[:-1]) if a.endswith(".*") else name == a
                      for a in ALLOWED if a)
        return not allowed and any(name == b or name.startswith(b + ".") for b in BLOCKED)

    class Refuse:
        attempts = []
        importing = None

        def find_spec(self, name, path=None, target=None):
            if refused(name):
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
    loaded = sorted(n for n in sys.modules if refused(n))
    print(json.dumps({"attempts": REFUSE.attempts, "errors": errors, "loaded": loaded}))
    """
)


@functools.cache
def _imports_refused(family: str, blocked: tuple[str, ...], allowed: tuple[str, ...], modules: tuple[str, ...]
                     ) -> dict:
    """Import ``modules`` (of the package ``family``) in turn in one fresh interpreter that refuses ``blocked``
    (packages, with their sub-modules) less ``allowed`` (exact names, or ``NAME.*`` for a package and its
    sub-modules).

    The same technique as :func:`run_without_sympy`: a refused package never enters ``sys.modules``, so every
    attempt reaches the finder and is attributed to the innermost ``family`` module on the stack.
    """
    completed = subprocess.run([sys.executable, "-c", _REFUSING, family, ",".join(blocked), ",".join(allowed),
                                ",".join(modules)], cwd=ROOT, capture_output=True, text=True, timeout=120,
                               check=False)
    assert completed.returncode == 0, completed.stderr[-4000:]
    return json.loads(completed.stdout.strip().splitlines()[-1])


def _refused_for(module: str, report: dict) -> list[str]:
    assert report["loaded"] == [], report["loaded"]
    assert module not in report["errors"], report["errors"].get(module)
    return [name for by, name in report["attempts"] if by == module]


@pytest.mark.parametrize("module", DERIVATION_MODULES)
def test_derivation_imports_only_the_contract_of_the_numeric_layer(module: str) -> None:
    report = _imports_refused("derivation", ("catapult",), _CONTRACT_ONLY, tuple(DERIVATION_MODULES))
    assert _refused_for(module, report) == [], f"{module} tried to import the numeric layer"


#: What the contract must not import: third-party packages and either layer.
_NOT_FOR_THE_CONTRACT = ("numpy", "sympy", "casadi", "matplotlib", "tomli_w", "catapult", "derivation")


@pytest.mark.parametrize("module", ["catapult.contract", *CONTRACT_MODULES])
def test_contract_needs_only_the_standard_library(module: str) -> None:
    report = _imports_refused("catapult.contract", _NOT_FOR_THE_CONTRACT, _CONTRACT_ONLY,
                              ("catapult.contract", *CONTRACT_MODULES))
    tried = _refused_for(module, report)
    assert tried == [], f"{module} imported {sorted(set(tried))}"


def test_the_refusing_interpreter_refuses() -> None:
    # The harness itself, on the standard library's email package: the names allowed exactly import, a blocked
    # one is refused, recorded and kept out of sys.modules.
    report = _imports_refused("email", ("email",), ("email", "email.errors"), ("email.errors", "email.message"))
    assert report == {"attempts": [["email.message", "email.message"]],
                      "errors": {"email.message": "email.message is blocked"}, "loaded": []}


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    """``(module, names)`` for every import statement of ``path`` (at any depth: lazy imports count), relative
    imports resolved; ``names`` are what a ``from`` import takes (``[]`` for a plain import)."""
    import ast

    rel = path.relative_to(ROOT).with_suffix("")
    package = list(rel.parts[:-1])
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            found.append((module, [a.name for a in node.names]))
    return found


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Every module of ``catapult`` -> the ``catapult`` modules it imports (``from P import M`` counts as ``P.M``
    when ``M`` is a module of the package ``P``)."""
    paths = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py")) if "__pycache__" not in p.parts}
    graph = {}
    for name, path in paths.items():
        targets = set()
        for module, names in _imports(path):
            if module.split(".")[0] != "catapult":
                continue
            subs = [f"{module}.{n}" for n in names if f"{module}.{n}" in paths]
            targets |= set(subs) if subs and len(subs) == len(names) else {module, *subs}
        graph[name] = targets - {name}
    return graph


#: The floors of ``catapult`` from the bottom (docs/architecture.md): a module imports only modules of its own
#: floor or of the floors below. Floor 0 is the contract, the error hierarchy and the package itself.
FLOORS: tuple[tuple[str, ...], ...] = (
    ("catapult", "catapult._moved", "catapult.errors", "catapult.contract"),
    ("catapult.runtime",),
    ("catapult.model",),
    ("catapult.simulate",),
    ("catapult.optimal_control",),
    ("catapult.control",),
    ("catapult.studies",),
    ("catapult.cli",),
)


def floor_of(module: str) -> int:
    """The floor of ``module`` (its longest prefix among :data:`FLOORS`)."""
    best = max((len(prefix), level) for level, prefixes in enumerate(FLOORS) for prefix in prefixes
               if module == prefix or (module.startswith(prefix + ".") and prefix != "catapult"))
    return best[1]


def test_every_module_has_a_floor() -> None:
    graph = import_graph()
    assert len(graph) > 40
    homeless = [m for m in graph if m != "catapult" and m not in FLOORS[0]
                and not any(m == p or m.startswith(p + ".") for floor in FLOORS for p in floor if p != "catapult")]
    assert homeless == [], f"modules on no floor of FLOORS: {homeless}"


def test_modules_import_only_their_floor_and_below() -> None:
    upward = sorted((m, t) for m, targets in import_graph().items() for t in targets if floor_of(t) > floor_of(m))
    assert upward == [], "imports of a higher floor: " + ", ".join(f"{m} -> {t}" for m, t in upward)


def test_floor_check_sees_an_upward_import() -> None:
    # The rule itself on a made-up pair: the simulation importing the command line is refused, the reverse not.
    assert floor_of("catapult.simulate.result") > floor_of("catapult.model.parameters")
    assert floor_of("catapult.cli.simulate") > floor_of("catapult.simulate.launch")
    assert floor_of("catapult.contract.schema") == floor_of("catapult.errors") == 0


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of ``graph`` with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycles() -> None:
    # Lazy imports count: figures depend on results, the command line on the domain packages, never back.
    assert _cycles(import_graph()) == []


def test_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_catapult_reaches_the_derivation_only_through_its_entry_point() -> None:
    # Static: every import of ``derivation`` anywhere in catapult/ names derivation.command.
    found = [(path.relative_to(ROOT).as_posix(), module) for path in sorted(PACKAGE.rglob("*.py"))
             for module, _ in _imports(path) if module.split(".")[0] == "derivation"]
    assert found, "catapult derive must reach the derivation somewhere"
    assert {n for _, n in found} == {"derivation.command"}, found
