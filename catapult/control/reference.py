"""The reference a launch controller tracks: the nominal open-loop launch of a thrust profile, sample by sample.

The launcher knows only the nominal model. Its plan is a profile (the optimiser's optimum,
:meth:`catapult.optimal_control.OptimalLaunch.profile_table`, or any ``catapult-profile/1`` table, or the
paper's constant acceleration); the reference is that plan flown open loop on the nominal model
(:func:`catapult.simulate.simulate_launch`, the variable-step integrator), sampled at the controller's sample
times up to the release. So on the nominal model the closed loop has nothing to correct, and what it corrects
on another model is that model's departure from the plan.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from catapult.model.parameters import CatapultConfig, default_config
from catapult.model.profiles import CONSTANT_PROFILE, ProfileTable, load_profile
from catapult.simulate import InputRejected, SimulationOptions, simulate_launch
from catapult.simulate.thrust import ConstantAcceleration

__all__ = ["Reference"]


@dataclass(frozen=True)
class Reference:
    """The nominal open-loop launch, at the sample times ``k * period_s`` up to the release (its last entry).

    Attributes
    ----------
    config : CatapultConfig
        The nominal configuration (what the controller knows).
    profile : ProfileTable or ConstantAcceleration or None
        The plan flown open loop (None: the constant acceleration of ``config``).
    t_s : numpy.ndarray
        Times [s], shape ``(n,)``: the samples, then the release.
    states : numpy.ndarray
        States of the pair, shape ``(n, 12)``.
    position_m, speed_mps, accel_mps2 : numpy.ndarray
        Track position [m], speed [m/s] and along-track acceleration [m/s^2], shape ``(n,)``.
    thrust_N : numpy.ndarray
        The motor's commanded thrust [N] (the delivered one over the nominal ``motor.force_factor``).
    uav_thrust_N : numpy.ndarray
        The UAV's propeller thrust [N].
    """

    config: CatapultConfig
    profile: ProfileTable | ConstantAcceleration | None
    t_s: np.ndarray
    states: np.ndarray
    position_m: np.ndarray
    speed_mps: np.ndarray
    accel_mps2: np.ndarray
    thrust_N: np.ndarray
    uav_thrust_N: np.ndarray

    @property
    def release_speed_mps(self) -> float:
        """The plan's release speed on the nominal model [m/s]: the controller's target."""
        return float(self.speed_mps[-1])

    @property
    def release_position_m(self) -> float:
        """Where the plan releases [m along the rails]."""
        return float(self.position_m[-1])

    @classmethod
    def of_launch(cls, config: CatapultConfig | None = None,
                  profile: ProfileTable | ConstantAcceleration | str | os.PathLike[str] | None = None, *,
                  period_s: float | None = None) -> Reference:
        """The nominal open-loop launch of ``profile`` on ``config``, sampled every ``period_s``.

        Parameters
        ----------
        config : CatapultConfig, optional
            The nominal configuration (defaults when omitted).
        profile : ProfileTable, ConstantAcceleration, str or path, optional
            The plan, as for :func:`~catapult.simulate.simulate_launch`.
        period_s : float, optional
            Sample period [s]; ``1 / control.rate_Hz`` when omitted.

        Raises
        ------
        InputRejected
            The plan does not release the UAV on the nominal model, or touches a rail.
        """
        config = default_config() if config is None else config
        period = 1.0 / config.control.rate_Hz if period_s is None else float(period_s)
        if isinstance(profile, str) and profile == CONSTANT_PROFILE:
            profile = None
        elif isinstance(profile, str | os.PathLike):
            profile = load_profile(profile)
        result = simulate_launch(config, profile, options=SimulationOptions(output_step_s=period))
        if result.release is None or result.contact is not None:
            why = "touches a rail" if result.contact is not None else "does not release the UAV"
            raise InputRejected(f"reference: the plan {result.profile} {why} on the nominal model (outcome "
                                f"{result.summary['outcome']}): a controller needs a plan that releases",
                                field="profile")
        run = result.attached.runs[0]
        t = run.t
        keep = np.concatenate([[True], np.diff(t) > 1e-12])
        channels = run.channel_table()
        names = run.model.channel_names

        def column(name: str) -> np.ndarray:
            return channels[keep, names.index(name)]

        force_factor = config.motor.force_factor
        return cls(config, profile, t[keep], run.x[keep], column("x_track_m"),
                   column("v_track_mps"), column("accel_track_mps2"), column("thrust_N") / force_factor,
                   column("uav_thrust_N"))

    @classmethod
    def of_optimum(cls, optimum: Any, *, period_s: float | None = None) -> Reference:
        """The reference of an optimum (:class:`catapult.optimal_control.OptimalLaunch`): its thrust table flown
        on its verification configuration (released where the optimum releases).

        Parameters
        ----------
        optimum : OptimalLaunch
            The optimiser's result.
        period_s : float, optional
            Sample period [s].
        """
        return cls.of_launch(optimum.verification_config(), optimum.profile_table(), period_s=period_s)
