"""Studies with the motor flown open loop or by a launch controller, on the same samples.

A launcher knows only the nominal model. For ``controller = none``, ``lqr`` or ``mpc`` the study first flies its plan
(the profile, or the constant acceleration of the nominal configuration) open loop on the nominal model
(:class:`catapult.control.Reference`); then every sample

* ``none``: flies the nominal thrust table of that launch against time, open loop (a thrust table given as the
  profile is flown as it is): what the sample's parameters change reaches the release speed unopposed;
* ``lqr``: is flown by the position-scheduled LQR designed once about the nominal launch
  (:class:`catapult.control.LqrController`), its measurement noise seeded with ``control.noise_seed`` plus the
  sample's index;
* ``mpc``: is flown by the shrinking-horizon MPC (:class:`catapult.control.MpcController`), its tables from the
  same nominal launch, its noise seeded the same way.

A sample's own ``[control]`` and ``[motor]`` limits reach its controller: the sampling, latency, noise, weights
and limits of the launch are those of the sample's configuration (:meth:`StudyControl.controller`; the design is
redone on the nominal launch when they differ from the nominal ones, the reference re-sampled when the rate
does). All three report ``release_speed_error_mps`` against the same target, the nominal launch's release speed.
Without a ``controller`` a study keeps its old meaning: the profile (a commanded acceleration is then met by
inverting the sample's own model, so its release speed does not vary).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum

import numpy as np

from catapult.contract.enums import coerce
from catapult.model.parameters import CatapultConfig
from catapult.model.profiles import Axis, ProfileTable, Quantity

__all__ = ["THRUST_KNOT_STEP_S", "ControllerChoice", "StudyControl", "prepare_control"]

#: Knot spacing of the nominal thrust table flown open loop [s]: the thrust of a launch varies smoothly (the
#: drag grows with the speed), so linear interpolation between 10 ms knots is within 1e-3 N of it.
THRUST_KNOT_STEP_S = 0.01


class ControllerChoice(StrEnum):
    """What flies the motor in a study's launches (``--controller``).

    Attributes
    ----------
    NONE
        The nominal thrust table, open loop.
    LQR
        The position-scheduled LQR of :mod:`catapult.control.lqr`.
    MPC
        The shrinking-horizon model-predictive law of :mod:`catapult.control.mpc`.
    """

    NONE = "none"
    LQR = "lqr"
    MPC = "mpc"


@dataclass(frozen=True)
class StudyControl:
    """How a study's launches are flown (picklable: it travels to the workers).

    Attributes
    ----------
    choice : ControllerChoice
        Open loop, the LQR or the MPC.
    profile : ProfileTable or None
        What every launch is simulated with: the open-loop thrust table (``none``), or the plan for its braking
        and UAV thrust (``lqr``, ``mpc``; None for the constant acceleration).
    design : LqrDesign, MpcDesign or None
        The law's gains or tables (``lqr``, ``mpc``), designed on the nominal configuration.
    target_speed_mps : float
        The nominal launch's release speed [m/s], the target of ``release_speed_error_mps``.
    """

    choice: ControllerChoice
    profile: ProfileTable | None
    design: object | None
    target_speed_mps: float

    def controller(self, sample: int, config: CatapultConfig) -> object | None:
        """The controller of one sample (None for ``none``), with the settings of the sample's ``config``.

        Its noise is seeded ``control.noise_seed + sample``; when the sample's other settings (rate, latency,
        noise, weights, limits, the MPC's parameters) differ from the design's, the law is designed again about
        the nominal launch with them (:func:`catapult.control.design_lqr`, :func:`catapult.control.design_mpc`).

        Parameters
        ----------
        sample : int
            The sample's index.
        config : CatapultConfig
            The sample's configuration (the plant; its ``[control]`` and ``[motor]`` limits are the launcher's).
        """
        if self.choice is ControllerChoice.NONE:
            return None
        from catapult.control import ControlSettings, LqrController, MpcController, Reference, design_lqr, design_mpc

        design = self.design
        wanted = replace(ControlSettings.from_config(config), noise_seed=design.settings.noise_seed)  # type: ignore[attr-defined]
        if wanted != design.settings:  # type: ignore[attr-defined]
            reference = design.reference  # type: ignore[attr-defined]
            if wanted.period_s != design.settings.period_s:  # type: ignore[attr-defined]
                reference = Reference.of_launch(reference.config, reference.profile, period_s=wanted.period_s)
            design = (design_lqr if self.choice is ControllerChoice.LQR else design_mpc)(reference, wanted)
        law = LqrController(design) if self.choice is ControllerChoice.LQR else MpcController(design)  # type: ignore[arg-type]
        return law.reseeded(int(config.control.noise_seed) + sample)


def _thrust_table(reference: object, plan: ProfileTable | None) -> ProfileTable:
    """The nominal launch's commanded thrust against time, knots every :data:`THRUST_KNOT_STEP_S` and at the
    release; the plan's braking and UAV thrust kept."""
    t, thrust = reference.t_s, reference.thrust_N  # type: ignore[attr-defined]
    knots = np.unique(np.concatenate([np.arange(0.0, t[-1], THRUST_KNOT_STEP_S), [t[-1]]]))
    values = np.interp(knots, t, thrust)
    return ProfileTable(Axis.TIME, Quantity.THRUST, knots, values,
                        uav_thrust_N=None if plan is None else plan.uav_thrust_N,
                        meta={"generator": "catapult.studies.controlled", "open_loop_of": "the nominal launch"},
                        braking=None if plan is None else plan.braking)


def prepare_control(choice: ControllerChoice | str, config: CatapultConfig, plan: ProfileTable | None
                    ) -> StudyControl:
    """Fly ``plan`` on the nominal ``config`` and prepare ``choice`` (see the module docstring).

    Parameters
    ----------
    choice : ControllerChoice or str
        ``none``, ``lqr`` or ``mpc``.
    config : CatapultConfig
        The nominal configuration.
    plan : ProfileTable or None
        The profile (None: the constant acceleration).

    Raises
    ------
    catapult.studies.uncertainty.UncertaintyError
        An unknown choice (naming ``--controller``).
    catapult.simulate.InputRejected
        A plan that does not release the UAV on the nominal model.
    """
    from catapult.control import Reference, design_lqr, design_mpc
    from catapult.studies.uncertainty import UncertaintyError

    choice = coerce(ControllerChoice, choice, field="--controller", error=UncertaintyError)
    reference = Reference.of_launch(config, plan)
    if choice is ControllerChoice.NONE:
        flown = plan if (plan is not None and plan.axis is Axis.TIME and plan.quantity is Quantity.THRUST) \
            else _thrust_table(reference, plan)
        return StudyControl(choice, flown, None, reference.release_speed_mps)
    design = design_lqr(reference) if choice is ControllerChoice.LQR else design_mpc(reference)
    return StudyControl(choice, plan, design, reference.release_speed_mps)
