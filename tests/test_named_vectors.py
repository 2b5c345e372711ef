"""No code outside ``catapult/contract/`` reads a vector of the model by an integer position.

A static check (``ast``, no imports of the checked modules, well under a second): it flags a subscript by an
integer literal (``v[1]``, ``v[-1]``, ``v[:3]``) of an expression that is known to be a vector laid out by
the contract:

* an exported function's output taken by name, ``out["track"]`` (every output of
  :data:`catapult.contract.model.FUNCTIONS` with more than one row), and a name bound to one in the same scope
  (``track = out["track"]``; a name that is also bound to anything else there is left alone);
* a symbolic or packed vector of a contract layout, ``STATE.casadi_sym(ca.SX)``, ``STATE.pack(...)``,
  ``OUTPUTS["track"].sympy_symbols()``, and a name bound to one;
* the derivation's symbolic vectors ``STATE``, ``WRENCH``, ``MASS`` (``derivation.symbols``);
* a state trajectory's column, ``run.x[:, 4]`` (the ``x`` attribute with a two-dimensional index).

What it cannot see (a vector passed through a call, a position stored in a variable first) is left to
review; what it sees is exact, so a hit is always a real position. The self-test below feeds it a snippet
with each kind of violation and of allowed access.
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import pytest

from catapult.contract.model import FUNCTIONS

ROOT = Path(__file__).resolve().parents[1]
#: Packages checked (``catapult/contract/`` defines the layouts; ``generated/`` is written by the derivation).
CHECKED = ("catapult", "derivation")
#: Outputs of the exported functions that hold several numbers (source: the contract's signatures).
VECTOR_OUTPUTS = frozenset(name for s in FUNCTIONS.values() for name, rows, _ in s.outputs if rows > 1)
#: Methods of a contract layout that return a vector in its order.
LAYOUT_VECTORS = frozenset({"casadi_sym", "pack", "sympy_symbols"})
#: Names of contract layouts (as the modules import them) and the derivation's symbolic vectors.
LAYOUT_NAMES = frozenset({"STATE", "WRENCH", "MASS", "CART_INPUTS", "CART_ALONE_INPUTS", "UAV_INPUTS", "P",
                          "STATE_LAYOUT", "WRENCH_LAYOUT", "MASS_LAYOUT"})
SYMBOLIC_VECTORS = frozenset({"STATE", "WRENCH", "MASS"})


def _is_int_literal(node: ast.AST | None) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        node = node.operand
    return isinstance(node, ast.Constant) and isinstance(node.value, int) and not isinstance(node.value, bool)


def _positional(index: ast.AST) -> bool:
    """Whether a one-dimensional index is an integer literal or a slice with an integer bound."""
    if isinstance(index, ast.Slice):
        return any(_is_int_literal(b) for b in (index.lower, index.upper))
    return _is_int_literal(index)


def _is_layout(node: ast.AST) -> bool:
    """``STATE`` (an imported layout) or ``OUTPUTS["track"]``."""
    if isinstance(node, ast.Name):
        return node.id in LAYOUT_NAMES
    return (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id == "OUTPUTS"
            and isinstance(node.slice, ast.Constant))


def _is_vector(node: ast.AST, bound: frozenset[str]) -> bool:
    """Whether ``node`` is known to be a vector laid out by the contract."""
    if isinstance(node, ast.Name):
        return node.id in bound
    if isinstance(node, ast.Subscript):
        key = node.slice
        return isinstance(key, ast.Constant) and isinstance(key.value, str) and key.value in VECTOR_OUTPUTS
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        return node.func.attr in LAYOUT_VECTORS and _is_layout(node.func.value)
    return False


def _targets(target: ast.AST) -> list[ast.AST]:
    return list(target.elts) if isinstance(target, ast.Tuple | ast.List) else [target]


def _bound_vectors(scope: ast.AST, symbolic: bool) -> frozenset[str]:
    """Names bound only to contract vectors among the statements of ``scope`` (not in nested functions)."""
    vector: set[str] = set(SYMBOLIC_VECTORS) if symbolic else set()
    other: set[str] = set()
    for node in _own_nodes(scope):
        if isinstance(node, ast.Assign):
            for target in node.targets:
                names, values = _targets(target), None
                if isinstance(node.value, ast.Tuple | ast.List) and len(node.value.elts) == len(names):
                    values = node.value.elts
                for k, name in enumerate(names):
                    if isinstance(name, ast.Name):
                        value = values[k] if values is not None else (node.value if len(names) == 1 else None)
                        is_vector = value is not None and _is_vector(value, frozenset())
                        (vector if is_vector else other).add(name.id)
        elif isinstance(node, ast.AnnAssign | ast.AugAssign | ast.For | ast.NamedExpr | ast.withitem):
            target = node.optional_vars if isinstance(node, ast.withitem) else node.target
            for name in ast.walk(target) if target is not None else ():
                if isinstance(name, ast.Name) and isinstance(name.ctx, ast.Store):
                    other.add(name.id)
    return frozenset(vector - other) if not symbolic else frozenset((vector - other) | SYMBOLIC_VECTORS)


def _own_nodes(scope: ast.AST) -> list[ast.AST]:
    """Every node of ``scope`` outside the functions and classes nested in it."""
    out, stack = [], list(ast.iter_child_nodes(scope))
    while stack:
        node = stack.pop()
        out.append(node)
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef | ast.Lambda):
            stack.extend(ast.iter_child_nodes(node))
    return out


def positional_reads(source: str, derivation: bool = False) -> list[tuple[int, str]]:
    """``(line, text)`` of every read of a contract vector by an integer position in ``source``.

    Parameters
    ----------
    source : str
        Python source of one module.
    derivation : bool
        Whether the module belongs to the derivation (whose ``STATE``, ``WRENCH``, ``MASS`` are symbolic
        vectors).
    """
    tree = ast.parse(source)
    scopes = [tree, *(n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef))]
    module_bound = _bound_vectors(tree, derivation)
    hits: list[tuple[int, str]] = []
    for scope in scopes:
        bound = module_bound | _bound_vectors(scope, False) if scope is not tree else module_bound
        for node in _own_nodes(scope):
            if not isinstance(node, ast.Subscript):
                continue
            index = node.slice
            if (isinstance(node.value, ast.Attribute) and node.value.attr == "x" and isinstance(index, ast.Tuple)
                    and len(index.elts) == 2 and _positional(index.elts[1])):
                hits.append((node.lineno, ast.unparse(node)))
            elif _is_vector(node.value, bound) and not isinstance(index, ast.Tuple) and _positional(index):
                hits.append((node.lineno, ast.unparse(node)))
    return sorted(set(hits))


def _modules() -> list[Path]:
    return sorted(p for package in CHECKED for p in (ROOT / package).rglob("*.py") if "__pycache__" not in p.parts)


def test_the_check_finds_each_kind_of_positional_read() -> None:
    # Expected hits written out by hand from the snippet: one per violating line, none for the named reads.
    snippet = textwrap.dedent('''
        def f(out, run, q):
            track = out["track"]
            speed = track[1]                       # hit: a bound output by position
            ok = OUTPUTS["track"].unpack(track)["xdot_m"]
            x = STATE.casadi_sym(ca.SX)
            theta = x[4]                           # hit: a symbolic state by position
            hook = out["attachment_wrench"][:3]    # hit: a slice with a literal bound
            gap = out["gaps"][i]                   # a variable position: not a literal
            col = run.x[:, 0]                      # hit: a state trajectory's column
            last = run.x[-1, STATE.index("theta")]
            named = out["track"][STATE.index("x_f")]
            other = q[0]                           # q is not known to be a contract vector
            return speed, ok, theta, hook, gap, col, last, named, other

        def g(out, config):
            track = out["track"]
            track = config.track                   # rebound to something else: left alone
            return track[0]
    ''')
    assert positional_reads(snippet) == [
        (4, "track[1]"), (7, "x[4]"), (8, "out['attachment_wrench'][:3]"), (10, "run.x[:, 0]")]
    assert positional_reads("theta = STATE[4]\n", derivation=True) == [(1, "STATE[4]")]


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_positional_reads_of_contract_vectors(path: Path) -> None:
    rel = path.relative_to(ROOT)
    hits = positional_reads(path.read_text(encoding="utf-8"), derivation=rel.parts[0] == "derivation")
    assert hits == [], f"{rel}: read by position, not by name: " + "; ".join(f"line {n}: {t}" for n, t in hits)
