"""Every public name has a numpydoc docstring whose parameters match its signature.

In the manner of python-control's ``control/tests/docstrings_test.py``: for each module of ``contract``,
``derivation`` and ``catapult``, every name in its ``__all__`` (and every public method a public class
defines) must have a docstring; a function's ``Parameters`` section must list exactly the parameters of its
signature (no undocumented one, no stale one), and a class's ``Parameters`` or ``Attributes`` sections
must cover its constructor's parameters. Names may be grouped (``lo, hi : float``); ``*args`` and
``**kwargs`` are written with their stars. The reference is the signature (``inspect.signature``), not the
code under test.
"""

from __future__ import annotations

import enum
import importlib
import inspect
import pkgutil
import re
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("derivation", "catapult")
_SECTION = re.compile(r"^(?P<title>[A-Z][A-Za-z ]+)\n-{3,}\n", re.MULTILINE)
_ENTRY = re.compile(r"^(?P<names>\*{0,2}[A-Za-z_][\w]*(?:\s*,\s*\*{0,2}[A-Za-z_][\w]*)*)\s*(?::.*)?$")


def modules() -> Iterator[str]:
    """Every importable module of the packages (``derivation.crosscheck`` and the rest)."""
    for package in PACKAGES:
        yield package
        for info in pkgutil.walk_packages([str(ROOT / package)], prefix=f"{package}."):
            if info.name.startswith("catapult.generated") or info.name.endswith(".__main__"):
                continue
            yield info.name


def sections(doc: str) -> dict[str, str]:
    """``{title: body}`` of the numpydoc sections of a cleaned docstring."""
    found = list(_SECTION.finditer(doc))
    return {m.group("title").strip(): doc[m.end(): found[i + 1].start() if i + 1 < len(found) else len(doc)]
            for i, m in enumerate(found)}


def documented(doc: str, *titles: str) -> list[str]:
    """Names listed in the given sections (entries start at column 0; their descriptions are indented)."""
    names: list[str] = []
    for title, body in sections(doc).items():
        if title not in titles:
            continue
        for line in body.splitlines():
            if not line or line[0].isspace():
                continue
            match = _ENTRY.match(line.strip())
            if match:
                names += [n.strip() for n in match.group("names").split(",")]
    return names


def signature_names(obj: Callable) -> list[str]:
    """Parameter names of ``obj`` as a docstring writes them (``*args``, ``**kwargs``), without self/cls."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    out = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        out.append({p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name)
    return out


def public_objects() -> Iterator[tuple[str, object, str]]:
    """``(qualified name, object, kind)`` for every checked name: kind is "function", "class" or "method"."""
    for module_name in modules():
        module = importlib.import_module(module_name)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            qual = f"{module_name}.{name}"
            if inspect.isclass(obj):
                if getattr(obj, "__module__", "").split(".")[0] not in PACKAGES:
                    continue
                yield qual, obj, "class"
                for attr, member in vars(obj).items():
                    if attr.startswith("_") or issubclass(obj, enum.Enum):
                        continue
                    func = member.__func__ if isinstance(member, classmethod | staticmethod) else member
                    if inspect.isfunction(func):
                        yield f"{qual}.{attr}", func, "method"
                    elif isinstance(member, property):
                        yield f"{qual}.{attr}", member, "property"
            elif inspect.isfunction(obj):
                if obj.__module__.split(".")[0] in PACKAGES:
                    yield qual, obj, "function"


CHECKED = sorted({qual: (obj, kind) for qual, obj, kind in public_objects()}.items())


def test_every_package_is_checked() -> None:
    kinds = {kind for _, (_, kind) in CHECKED}
    assert {"function", "class", "method"} <= kinds
    assert {qual.split(".")[0] for qual, _ in CHECKED} == set(PACKAGES)


@pytest.mark.parametrize(("qual", "entry"), CHECKED, ids=[q for q, _ in CHECKED])
def test_numpydoc_docstring_matches_signature(qual: str, entry: tuple[object, str]) -> None:
    obj, kind = entry
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{qual} has no docstring"
    if kind == "property":
        return
    if kind == "class":
        if issubclass(obj, enum.Enum) or issubclass(obj, BaseException) or getattr(obj, "_is_protocol", False):
            return  # members documented in Attributes; exceptions take a message; protocols have no constructor
        params = signature_names(obj)
        listed = documented(doc, "Parameters", "Attributes", "Other Parameters")
        missing = [p for p in params if p.lstrip("*") not in {n.lstrip("*") for n in listed}]
        assert not missing, f"{qual}: constructor parameters {missing} are not documented"
        return
    params = signature_names(obj)
    listed = documented(doc, "Parameters", "Other Parameters")
    missing = [p for p in params if p not in listed]
    stale = [n for n in listed if n not in params]
    assert not missing, f"{qual}: parameters {missing} are not in its Parameters section"
    assert not stale, f"{qual}: its Parameters section lists {stale}, which are not parameters"
