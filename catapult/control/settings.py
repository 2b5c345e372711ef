"""The controller's sampling, sensor noise, motor limits and LQR weights, from the validated configuration.

Every number comes from the ``[control]`` and ``[motor]`` tables of the configuration
(:data:`catapult.contract.schema.CONTROL`, :data:`catapult.contract.schema.MOTOR`), validated there with its unit,
range and source; a bad value is refused when the configuration is built, naming the field
(``with_values(config, {"control.rate_Hz": 0})`` raises :class:`~catapult.model.parameters.ConfigError` for
``control.rate_Hz``).
"""

from __future__ import annotations

from dataclasses import dataclass

from catapult.model.parameters import CatapultConfig

__all__ = ["ControlSettings"]


@dataclass(frozen=True)
class ControlSettings:
    """What a launch controller needs to know of the drive, the encoder and the motor.

    Attributes
    ----------
    period_s : float
        Sample period ``1 / control.rate_Hz`` [s].
    latency_s : float
        Delay from a sample to its command's application ``control.latency_s`` [s].
    position_noise_m, speed_noise_mps : float
        Standard deviations of the measured track position [m] and speed [m/s] (white, per sample).
    noise_seed : int
        Seed of the measurement noise.
    max_force_N : float
        The motor's thrust limit ``motor.max_force_N`` [N]: no command beyond ``+-max_force_N``.
    max_slew_Nps : float
        The motor's slew limit ``motor.max_slew_Nps`` [N/s]: no command changes by more than
        ``max_slew_Nps * period_s`` from the previous one.
    speed_scale_mps, release_speed_scale_mps, thrust_scale_N : float
        Bryson scales of the LQR weights: ``q = 1 / speed_scale^2`` per sample, ``q_N = 1 / release_speed_scale^2``
        at the release, ``r = 1 / thrust_scale^2`` [m/s, m/s, N].
    mpc_nodes : int
        Intervals of the MPC's shrinking horizon (``control.mpc_nodes``).
    mpc_speed_scale_mps, mpc_thrust_scale_N, mpc_release_slack_scale_mps : float
        Bryson scales of the MPC's tracking cost and of its release condition's slack [m/s, N, m/s].
    mpc_observer_time_constant_s : float
        Time constant of the MPC's speed and disturbance observer [s].
    """

    period_s: float
    latency_s: float
    position_noise_m: float
    speed_noise_mps: float
    noise_seed: int
    max_force_N: float
    max_slew_Nps: float
    speed_scale_mps: float
    release_speed_scale_mps: float
    thrust_scale_N: float
    mpc_nodes: int
    mpc_speed_scale_mps: float
    mpc_thrust_scale_N: float
    mpc_release_slack_scale_mps: float
    mpc_observer_time_constant_s: float

    @classmethod
    def from_config(cls, config: CatapultConfig) -> ControlSettings:
        """The settings of ``config`` (its ``[control]`` and ``[motor]`` tables).

        Parameters
        ----------
        config : CatapultConfig
            A validated configuration.
        """
        c, m = config.control, config.motor
        return cls(period_s=1.0 / c.rate_Hz, latency_s=c.latency_s, position_noise_m=c.position_noise_m,
                   speed_noise_mps=c.speed_noise_mps, noise_seed=int(c.noise_seed), max_force_N=m.max_force_N,
                   max_slew_Nps=m.max_slew_Nps, speed_scale_mps=c.lqr_speed_scale_mps,
                   release_speed_scale_mps=c.lqr_release_speed_scale_mps, thrust_scale_N=c.lqr_thrust_scale_N,
                   mpc_nodes=int(c.mpc_nodes), mpc_speed_scale_mps=c.mpc_speed_scale_mps,
                   mpc_thrust_scale_N=c.mpc_thrust_scale_N,
                   mpc_release_slack_scale_mps=c.mpc_release_slack_scale_mps,
                   mpc_observer_time_constant_s=c.mpc_observer_time_constant_s)
