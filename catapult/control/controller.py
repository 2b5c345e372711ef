"""What every launch law shares: the encoder's noise, the motor's force and slew limits, the sampling.

:class:`LaunchController` implements the simulator's :class:`~catapult.simulate.closed_loop.SampledController`
protocol. A law (:class:`~catapult.control.lqr.LqrController`, or a model-predictive law built on the
optimiser's real-time iteration) supplies :meth:`LaunchController.law`, the thrust it wants from the measured
position and speed; this class adds the measurement noise before it and the limits after it, so that no
law ever commands beyond the motor:

``F_k = clip(clip(law(s_k + n_s, v_k + n_v, F_{k-1}), F_{k-1} - S T, F_{k-1} + S T), -F_max, F_max)``

with ``S = motor.max_slew_Nps``, ``T`` the sample period, ``F_max = motor.max_force_N`` and ``n_s``, ``n_v``
white Gaussian noise of standard deviations ``control.position_noise_m``, ``control.speed_noise_mps`` from a
generator seeded with ``control.noise_seed`` at every :meth:`LaunchController.start` (the same seed, the same
noise). ``F_{-1}`` is the thrust held at rest.
"""

from __future__ import annotations

import copy
import os
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import replace
from typing import Any, Self

import numpy as np

from catapult.control.reference import Reference
from catapult.control.settings import ControlSettings
from catapult.model.parameters import CatapultConfig
from catapult.model.profiles import ProfileTable
from catapult.simulate.closed_loop import Measurement
from catapult.simulate.thrust import ConstantAcceleration

__all__ = ["LaunchController"]


class LaunchController(ABC):
    """Base of the launch laws: noise, limits, sampling (see the module docstring).

    Parameters
    ----------
    settings : ControlSettings
        Sampling, noise, limits and weights.
    target_speed_mps : float
        The release speed the law aims at [m/s].
    """

    def __init__(self, settings: ControlSettings, target_speed_mps: float) -> None:
        self.settings = settings
        self.period_s = settings.period_s
        self.latency_s = settings.latency_s
        self.target_speed_mps = float(target_speed_mps)
        self._rng = np.random.default_rng(settings.noise_seed)
        self._previous = 0.0
        self._slew = settings.max_slew_Nps * settings.period_s

    #: The law's design function ``designer(reference) -> design`` (``design_lqr``, ``design_mpc``), whose
    #: result the law's constructor takes; set by each law.
    designer: Callable[[Reference], Any]

    @classmethod
    def about(cls, reference: Reference) -> Self:
        """The law designed about ``reference`` with the settings of its configuration (``cls.designer``).

        Parameters
        ----------
        reference : Reference
            The nominal launch.
        """
        return cls(cls.designer(reference))  # type: ignore[call-arg]

    def __copy__(self) -> Self:
        """A new law of the same design (its own compiled buffers and memory), with these settings."""
        other = type(self)(self.design)  # type: ignore[attr-defined,call-arg]
        other.settings = self.settings
        return other

    @staticmethod
    def _bind(fun: Any, inputs: tuple[np.ndarray, ...], outputs: tuple[np.ndarray, ...]) -> tuple[Any, Any]:
        """A compiled Function's buffer bound to ``inputs`` and ``outputs`` (float arrays, kept by the caller):
        ``(buffer, evaluate)``, one call of ``evaluate()`` per sample without allocating."""
        buffer, evaluate = fun.buffer()
        for i, arr in enumerate(inputs):
            buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(outputs):
            buffer.set_res(i, memoryview(arr))
        return buffer, evaluate

    @classmethod
    def for_optimum(cls, optimum: object) -> Self:
        """Design about an optimum (:meth:`Reference.of_optimum`, the settings of its configuration).

        Parameters
        ----------
        optimum : OptimalLaunch
            The optimiser's result (:func:`catapult.optimal_control.optimize`).
        """
        return cls.about(Reference.of_optimum(optimum))

    @classmethod
    def for_launch(cls, config: CatapultConfig | None = None,
                   profile: ProfileTable | ConstantAcceleration | str | os.PathLike[str] | None = None) -> Self:
        """Design about the nominal open-loop launch of ``profile`` on ``config`` (:meth:`Reference.of_launch`).

        Parameters
        ----------
        config : CatapultConfig, optional
            The nominal configuration (its ``[control]`` table gives the settings).
        profile : ProfileTable, ConstantAcceleration, str or path, optional
            The plan.
        """
        return cls.about(Reference.of_launch(config, profile))

    def reseeded(self, seed: int) -> LaunchController:
        """A copy whose measurement noise comes from ``seed`` (one per launch of a study).

        Parameters
        ----------
        seed : int
            The noise seed (>= 0).
        """
        other = copy.copy(self)
        other.settings = replace(self.settings, noise_seed=int(seed))
        return other

    def start(self, holding_thrust_N: float) -> None:
        """Reset before a launch: the noise generator from the seed, the previous command to the held thrust.

        Parameters
        ----------
        holding_thrust_N : float
            The thrust held at rest [N].
        """
        self._rng = np.random.default_rng(self.settings.noise_seed)
        self._previous = float(holding_thrust_N)

    def command(self, measurement: Measurement) -> float:
        """The thrust command [N] of one sample, within the motor's slew and force limits.

        Parameters
        ----------
        measurement : Measurement
            The truth at the sample; the encoder's noise is added here.
        """
        s = self.settings
        noise = self._rng.standard_normal(2)
        wanted = self.law(measurement.position_m + s.position_noise_m * noise[0],
                          measurement.speed_mps + s.speed_noise_mps * noise[1], self._previous)
        previous = self._previous
        limited = min(max(wanted, previous - self._slew), previous + self._slew)
        self._previous = min(max(limited, -s.max_force_N), s.max_force_N)
        return self._previous

    @abstractmethod
    def law(self, position_m: float, speed_mps: float, previous_N: float) -> float:
        """The thrust the law wants [N] from the measured track position [m] and speed [m/s] and the previous
        command [N], before the limits.

        Parameters
        ----------
        position_m, speed_mps : float
            Measured position and speed.
        previous_N : float
            The previous command.
        """
