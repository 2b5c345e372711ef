"""The model's parameters and what is computed on the model, below the simulation and the optimiser.

* :mod:`catapult.model.parameters`: the validated configuration (TOML), the parameter vector ``p``
  (paper sections 2-3, 7);
* :mod:`catapult.model.mass_properties`: the pair's mass, centre of mass and inertia from its parts (section 3);
* :mod:`catapult.model.levitation_fit`: the levitation law fitted to the measured force against gap (section 7);
* :mod:`catapult.model.equilibrium`: the static equilibrium of the levitating cart (the launch's rest state);
* :mod:`catapult.model.modes`: the oscillatory modes of the pair at that rest state (heave, pitch, ...);
* :mod:`catapult.model.point_mass`: the launch as a point mass, the analytic bounds of section 8;
* :mod:`catapult.model.uav_control`: the UAV's pitch hold after release;
* :mod:`catapult.model.profiles`: the linear motor's thrust profiles (``catapult-profile/1``).

Within the floor, ``parameters`` (with ``mass_properties``), ``levitation_fit`` and ``profiles`` need only the
contract; ``equilibrium``, ``modes``, ``point_mass`` and ``uav_control`` also load the exported functions
(:mod:`catapult.runtime`).
"""
