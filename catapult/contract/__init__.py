"""The model's contract: names, units, vector layouts, the parameter schema, limits and exported signatures.

Defined once here and imported by both layers (``derivation`` derives and exports to these layouts,
``catapult`` evaluates with them); neither holds a copy. Standard library only: importing it needs neither
SymPy nor CasADi nor NumPy.

* :mod:`catapult.contract.layout`: :class:`~catapult.contract.layout.Layout`, the named-layout helper (name -> slice,
  pack/unpack, symbolic vectors for SymPy and CasADi);
* :mod:`catapult.contract.model`: the state, wrench, mass, input and output layouts, the containers, the pitch guard,
  standard gravity and the exported functions' signatures;
* :mod:`catapult.contract.schema`: the parameter schema as data and the layout ``P`` of ``p``;
* :mod:`catapult.contract.atomic`: atomic file writes; :mod:`catapult.contract.enums`: coercion of user values to enums.
"""
