"""Numeric layer of the catapult toolkit: CasADi functions, parameters, simulation, optimal control.

Nothing here imports SymPy: the functions are loaded from the artifacts that ``catapult derive`` writes
to ``generated/``. The sub-packages are floors, each importing only those below it
(``docs/architecture.md``):

* :mod:`catapult.contract`: names, units, vector layouts, the parameter schema (standard library only; the
  derivation imports it too);
* :mod:`catapult.runtime`: the exported functions loaded and compiled;
* :mod:`catapult.model`: the parameters and what is computed on the model (equilibrium, point-mass bound,
  the UAV's pitch hold, the motor's thrust profiles);
* :mod:`catapult.simulate`, :mod:`catapult.optimal_control`, :mod:`catapult.studies`: the launch simulated,
  optimised, studied over uncertain parameters;
* :mod:`catapult.cli`: the ``catapult`` command, on top; nothing below imports it.

Importing this package costs nothing beyond the standard library (the contract is imported through it).
The module paths of the flat layout before these floors (``catapult.parameters``, ``catapult.functions``,
...) still import, as the same modules, with a :class:`DeprecationWarning` naming the new path
(:mod:`catapult._moved`).
"""

from catapult import _moved

__version__ = "0.1.0"

_moved.install()
