"""Numeric layer of the catapult toolkit: CasADi functions, parameters, simulation, optimal control.

Nothing here imports SymPy: the functions are loaded from the artifacts that ``catapult derive`` writes
to ``generated/``.
"""

__version__ = "0.1.0"
