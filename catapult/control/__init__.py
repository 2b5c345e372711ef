"""The launch controller: the linear motor's thrust as feedback on the encoder, sampled, in the loop.

Quick start::

    from catapult.control import LqrController
    from catapult.optimal_control import optimize
    from catapult.simulate import simulate_launch

    best = optimize(nominal)                                    # the plan, on the nominal model
    controller = LqrController.for_optimum(best)                # gains about it (position-scheduled LQR)
    result = simulate_launch(true_config, best.profile_table(), controller=controller)
    result.summary["release_speed_error_mps"]

Modules: :mod:`~catapult.control.settings` (sampling, noise, limits and weights from the ``[control]`` and
``[motor]`` tables), :mod:`~catapult.control.reference` (the nominal open-loop launch a law tracks),
:mod:`~catapult.control.controller` (what every law shares: noise, force and slew limits),
:mod:`~catapult.control.riccati` (the backward Riccati recursion), :mod:`~catapult.control.lqr` (the
position-scheduled LQR, its gains from ``cart_ode_jac_x`` and ``cart_ode_jac_u``), :mod:`~catapult.control.mpc`
(the shrinking-horizon MPC: one real-time SQP iteration per sample), :mod:`~catapult.control.codegen`
(the LQR law and the MPC step as C99 for the drive). A new law subclasses
:class:`LaunchController` and supplies ``law``; the simulator takes any
:class:`~catapult.simulate.closed_loop.SampledController`.
"""

from catapult.control.controller import LaunchController
from catapult.control.lqr import LqrController, LqrDesign, design_lqr
from catapult.control.mpc import MpcController, MpcDesign, design_mpc
from catapult.control.reference import Reference
from catapult.control.riccati import RiccatiSolution, riccati_backward
from catapult.control.settings import ControlSettings

__all__ = [
    "ControlSettings",
    "LaunchController",
    "LqrController",
    "LqrDesign",
    "MpcController",
    "MpcDesign",
    "Reference",
    "RiccatiSolution",
    "design_lqr",
    "design_mpc",
    "riccati_backward",
]
