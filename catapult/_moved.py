"""The module paths of the flat layout, kept importable as aliases of the modules' new homes.

``import catapult.parameters`` (or ``from catapult.functions import load``) imports
``catapult.model.parameters`` (``catapult.runtime.functions``) and registers the same module object under the
old name, so both names share one module (its classes, caches and state), with a :class:`DeprecationWarning`
that names the new path. Standard library only: :mod:`catapult` installs the finder when it is imported.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from types import ModuleType

__all__ = ["MOVED", "install"]

#: Old module path -> the module's path now.
MOVED: dict[str, str] = {
    "catapult.mass_properties": "catapult.model.mass_properties",
    "catapult.levitation_fit": "catapult.model.levitation_fit",
    "catapult.parameters": "catapult.model.parameters",
    "catapult.equilibrium": "catapult.model.equilibrium",
    "catapult.point_mass": "catapult.model.point_mass",
    "catapult.uav_control": "catapult.model.uav_control",
    "catapult.profiles": "catapult.model.profiles",
    "catapult.compiled": "catapult.runtime.compiled",
    "catapult.functions": "catapult.runtime.functions",
    "catapult.simulate.cli": "catapult.cli.simulate",
    "catapult.optimal_control.cli": "catapult.cli.optimize",
    "catapult.studies.cli": "catapult.cli.montecarlo",
}


class _Alias(importlib.abc.Loader):
    """Loads an old path as the module at its new path (the same object, not a copy)."""

    def __init__(self, new: str) -> None:
        self.new = new
        self.spec: importlib.machinery.ModuleSpec | None = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        # stacklevel 2 is the importing statement: the warnings module skips importlib's own frames.
        warnings.warn(f"{spec.name} has moved to {self.new}: import it from there", DeprecationWarning,
                      stacklevel=2)
        module = importlib.import_module(self.new)
        self.spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run (the module at the new path is already executed); the import machinery has set the
        module's ``__spec__`` to the old path's, so give it back its own (``importlib.reload`` needs it)."""
        module.__spec__ = self.spec


class _Finder(importlib.abc.MetaPathFinder):
    """Finds the old paths of :data:`MOVED` (and only those)."""

    def find_spec(self, name: str, path: object = None, target: object = None
                  ) -> importlib.machinery.ModuleSpec | None:
        new = MOVED.get(name)
        if new is None:
            return None
        return importlib.util.spec_from_loader(name, _Alias(new))


_FINDER = _Finder()


def install() -> None:
    """Put the finder on ``sys.meta_path`` once (a re-import of :mod:`catapult` does not add another)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_FINDER)
