"""The exported CasADi Functions, loaded from ``generated/`` (written by ``catapult derive``).

Function names, inputs and outputs are the contract's (:data:`contract.model.FUNCTIONS`); ``MANIFEST.json``
records the layouts the artifacts were written for, :func:`layouts` reads them back, and :func:`load`
refuses artifacts written for other layouts than the contract's. Nothing here imports SymPy.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import casadi as ca

from contract.layout import Layout
from contract.model import FUNCTION_NAMES, FUNCTIONS

__all__ = ["FUNCTION_NAMES", "generated_dir", "layouts", "load", "manifest"]


def generated_dir() -> Path:
    """The folder holding the artifacts.

    In a source checkout (and an editable install) that is the repository's ``generated/``; in an installed
    wheel, the package data ``catapult.generated``.
    """
    checkout = Path(__file__).resolve().parents[1] / "generated"
    if (checkout / "MANIFEST.json").is_file():
        return checkout
    # catapult.generated has no __init__.py: resources.files() would give a MultiplexedPath, not a folder.
    return Path(__file__).resolve().parent / "generated"


@cache
def manifest() -> dict:
    """``generated/MANIFEST.json``: stamp, source hashes, layouts, signatures."""
    path = generated_dir() / "MANIFEST.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `catapult derive` to generate the model functions")
    return json.loads(path.read_text())


def layouts() -> dict[str, Layout]:
    """The layouts recorded in ``MANIFEST.json`` (``"x"``, ``"p"``, ``"wrench"``, ``"mass"``, ``"u.NAME"``)."""
    return {name: Layout.from_dict(record) for name, record in manifest().get("layouts", {}).items()}


def _check_layouts() -> None:
    """Raise ``ValueError`` when ``generated/`` was written for other layouts than the contract's."""
    from contract.model import FUNCTIONS, MASS, STATE, WRENCH
    from contract.schema import P

    expected = {"x": STATE, "p": P, "wrench": WRENCH, "mass": MASS}
    expected |= {f"u.{n}": layout for n, sig in FUNCTIONS.items() for layout in sig.inputs if layout.name == "u"}
    found = layouts()
    stale = sorted(name for name, layout in expected.items() if found.get(name) != layout)
    if stale or set(found) != set(expected):
        raise ValueError(f"generated/ was written for other layouts than the contract's ({', '.join(stale) or 'names'})"
                         ": run `catapult derive`")


@cache
def load(name: str) -> ca.Function:
    """Load the exported CasADi Function ``name`` from ``generated/``.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES`.

    Raises
    ------
    ValueError
        ``name`` is not an exported function, or the layouts ``generated/`` was written for or the
        function's named inputs and outputs differ from the contract's (a stale export).
    FileNotFoundError
        The artifact is missing.
    """
    if name not in FUNCTION_NAMES:
        raise ValueError(f"function name = {name!r}: expected one of {', '.join(FUNCTION_NAMES)}")
    _check_layouts()
    path = generated_dir() / f"{name}.casadi"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `catapult derive`")
    function = ca.Function.load(str(path))
    found = {"inputs": [[function.name_in(i), function.size1_in(i), function.size2_in(i)]
                        for i in range(function.n_in())],
             "outputs": [[function.name_out(i), function.size1_out(i), function.size2_out(i)]
                         for i in range(function.n_out())]}
    expected = FUNCTIONS[name].record()
    if found != expected:
        raise ValueError(f"{path}: signature {found}: expected {expected} (contract.model.FUNCTIONS): "
                         "run `catapult derive`")
    return function
