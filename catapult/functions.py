"""The exported CasADi Functions, loaded from ``generated/`` (written by ``catapult derive``).

Function names, inputs and outputs are those of DESIGN.md; the layout of ``p`` is
:data:`catapult.parameters.P_NAMES`. Nothing here imports SymPy.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import casadi as ca

__all__ = ["FUNCTION_NAMES", "generated_dir", "load", "manifest"]

#: Every function ``catapult derive`` exports.
FUNCTION_NAMES: tuple[str, ...] = (
    "cart_alone_ode", "cart_alone_outputs", "cart_ode", "cart_ode_jac_u", "cart_ode_jac_x", "cart_outputs",
    "release_state", "rigid_body_accel", "rigid_body_ode", "uav_ode", "uav_outputs", "uav_pitch_hold",
)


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
    """``generated/MANIFEST.json``: stamp, source hashes, parameter layout, signatures."""
    path = generated_dir() / "MANIFEST.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `catapult derive` to generate the model functions")
    return json.loads(path.read_text())


@cache
def load(name: str) -> ca.Function:
    """Load the exported CasADi Function ``name`` from ``generated/``.

    Raises
    ------
    ValueError
        ``name`` is not an exported function, or the parameter layout of ``generated/`` differs from
        :data:`catapult.parameters.P_NAMES` (a stale export).
    FileNotFoundError
        The artifact is missing.
    """
    if name not in FUNCTION_NAMES:
        raise ValueError(f"function name = {name!r}: expected one of {', '.join(FUNCTION_NAMES)}")
    from .parameters import P_NAMES

    if manifest().get("p_names") != list(P_NAMES):
        raise ValueError("generated/ was written for another parameter layout than catapult.parameters.P_NAMES: "
                         "run `catapult derive`")
    path = generated_dir() / f"{name}.casadi"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run `catapult derive`")
    return ca.Function.load(str(path))
