"""Result objects of a launch simulation: time series of each body, events, rail contact, summary, CSV.

Three time series (paper section 8, Figs. 5 and 6):

* ``attached``: cart and UAV as one body from the start until release (or until the run ends without one);
* ``cart``: the cart alone after release, until it stops, overruns the track or touches a rail;
* ``uav``: the UAV in free flight after release (``SimulationOptions.uav_flight_time_s``).

Each holds the times, the 12 states and named output channels (units in the names: ``_m``, ``_mps``,
``_N``, ...), computed from the exported functions when first asked for.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from catapult.contract.atomic import write_text_atomic
from catapult.contract.model import STANDARD_GRAVITY_MPS2, STATE
from catapult.errors import ExitCode
from catapult.model.parameters import CatapultConfig
from catapult.simulate.closed_loop import ControlRecord
from catapult.simulate.engine import SegmentRun, state_names
from catapult.simulate.events import CONTAINER_NAMES, EventKind
from catapult.simulate.options import AttachmentModel, SimulationOptions
from catapult.simulate.separation import Separation, separation
from catapult.simulate.thrust import MotorLaw

__all__ = ["SUMMARY_KEYS", "TWO_BODY_KEYS", "Contact", "Event", "LaunchOutcome", "LaunchResult", "TimeSeries",
           "UavOutcome"]


class LaunchOutcome(StrEnum):
    """How the cart's run ended (``summary["outcome"]``).

    Attributes
    ----------
    STOPPED
        The cart stopped on the track (the one good ending).
    RAIL_CONTACT
        A container touched its rail.
    OVERRUN
        The cart ran past the end of the braking section.
    LEFT_TRACK
        The cart left the track backwards (behind its start).
    TIME_LIMIT
        The simulated time ran out first.
    """

    STOPPED = "stopped"
    RAIL_CONTACT = "rail_contact"
    OVERRUN = "overrun"
    LEFT_TRACK = "left_track"
    TIME_LIMIT = "time_limit"


class UavOutcome(StrEnum):
    """How the UAV's free flight ended (``summary["uav_outcome"]``; None when it was never released).

    Attributes
    ----------
    FLYING
        Still flying at the end of the simulated flight (the good ending).
    CART_CONTACT
        Its underside touched the cart's deck after the release (:mod:`catapult.simulate.separation`).
    GROUND_CONTACT
        It came down to the ground.
    PITCH_LIMIT
        Its pitch reached the guard of the (5.6) singularity.
    """

    FLYING = "flying"
    CART_CONTACT = "cart_contact"
    GROUND_CONTACT = "ground_contact"
    PITCH_LIMIT = "pitch_limit"

#: Keys of :attr:`LaunchResult.summary` (and of ``catapult simulate --json``), in order.
SUMMARY_KEYS: tuple[str, ...] = (
    "release_time_s",
    "release_speed_mps",
    "release_position_m",
    "peak_accel_g",
    "uav_peak_accel_g",
    "min_gap_m",
    "min_gap_container",
    "pitch_at_release_rad",
    "uav_pitch_at_release_rad",
    "uav_airspeed_at_release_mps",
    "uav_height_gain_1s_m",
    "min_clearance_m",
    "cart_stop_position_m",
    "cart_stop_time_s",
    "contact",
    "overrun",
    "released",
    "outcome",
    "uav_outcome",
    "max_thrust_N",
    "thrust_saturated",
    "release_speed_error_mps",
    "thrust_margin_used",
    "controller_max_compute_s",
    "controller_deadline_misses",
    "controller_failures",
    "integrator",
    "model",
    "hook_peak_force_N",
    "hook_force_overshoot_N",
    "uav_max_deflection_m",
    "uav_max_rotation_rad",
    "hook_force_at_release_N",
    "hook_energy_at_release_J",
    "hook_speed_at_release_mps",
)
#: The summary keys of the two-body model only (None for the rigid one): the hook force's largest excess over the
#: one-body model's at the same state and inputs (its overshoot when it rings), the UAV's motion relative to the
#: cradle; with the release transient's keys (:meth:`LaunchResult._two_body_summary`).
_TWO_BODY_KEYS: dict[str, str] = {
    "hook_force_overshoot_N": "hook_force_excess_N",
    "uav_max_deflection_m": "hook_deflection_m",
    "uav_max_rotation_rad": "hook_rotation_rad",
}
#: Every summary key of the two-body model only (None for the rigid model).
TWO_BODY_KEYS: tuple[str, ...] = (*_TWO_BODY_KEYS, "hook_force_at_release_N", "hook_energy_at_release_J",
                                  "hook_speed_at_release_mps")

_GAP_COLUMNS = tuple(f"gap_{name.replace('-', '_')}_m" for name in CONTAINER_NAMES)
_HOOK_COLUMNS = ("hook_X_N", "hook_Y_N", "hook_Z_N", "hook_L_Nm", "hook_M_Nm", "hook_N_Nm")


@dataclass(frozen=True)
class TimeSeries:
    """Samples of one body over one phase.

    Attributes
    ----------
    name : str
        ``"attached"``, ``"cart"`` or ``"uav"``.
    t : numpy.ndarray
        Times [s], shape ``(n,)``: every output step, the phase's start and its end event. Where two
        segments meet (the end of the powered section) the junction appears twice, once with each
        segment's thrust.
    x : numpy.ndarray
        States, shape ``(n, 12)``, order :data:`~catapult.simulate.engine.STATE_NAMES`; the attached phase of
        the two-body model ``(n, 24)``, the cart's state then the UAV's
        (:data:`catapult.contract.model.TWO_BODY_STATE`, columns ``cart_x_f_m``, ..., ``uav_R_radps``).
    runs : tuple of SegmentRun
        The segments the phase consisted of (for the channels).
    """

    name: str
    t: np.ndarray
    x: np.ndarray
    runs: tuple[SegmentRun, ...] = field(repr=False)

    @classmethod
    def from_runs(cls, name: str, runs: list[SegmentRun]) -> TimeSeries:
        """The series of one body from its segment runs, concatenated in time.

        Parameters
        ----------
        name : str
            Name of the series (``attached``, ``cart`` or ``uav``).
        runs : list of SegmentRun
            The runs, in time order.
        """
        return cls(name, np.concatenate([r.t for r in runs]), np.vstack([r.x for r in runs]), tuple(runs))

    @property
    def state_names(self) -> tuple[str, ...]:
        """Column names of the states (units in the names)."""
        return state_names(self.x.shape[1])

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Names of the output channels (the same for every segment of a phase)."""
        return self.runs[0].model.channel_names

    @cached_property
    def channels(self) -> dict[str, np.ndarray]:
        """Output channels by name, each of shape ``(n,)``."""
        table = np.vstack([r.channel_table() for r in self.runs])
        return {name: table[:, i] for i, name in enumerate(self.channel_names)}

    def sample(self, i: int) -> dict[str, float]:
        """The channels at sample ``i`` only (without computing the whole series).

        Parameters
        ----------
        i : int
            Index of the sample.
        """
        i = i % len(self.t)
        for run in self.runs:
            if i < len(run.t):
                row = run.channel_table(i, i + 1)[0]
                return dict(zip(self.channel_names, (float(v) for v in row), strict=True))
            i -= len(run.t)
        raise IndexError(i)

    def monitored(self, name: str) -> np.ndarray:
        """A channel the summary reads, without computing the others: the gaps (cart phases, recorded during
        the integration), ``thrust_N``, ``accel_track_mps2`` and ``uav_accel_x_mps2`` (attached phase,
        evaluated over the samples at the first request).

        Parameters
        ----------
        name : str
            The channel's name.
        """
        return np.concatenate([r.monitored(name) for r in self.runs])

    def __getitem__(self, name: str) -> np.ndarray:
        """A state (``"theta_rad"``, ...) or a channel (``"gap_rear_left_m"``, ...) by name; in the two-body
        attached series a plain state name is the cart's (``"theta_rad"`` is ``"cart_theta_rad"``), as the cart's
        is the pair's state in the rigid model."""
        if name in self.state_names:
            return self.x[:, self.state_names.index(name)]
        if f"cart_{name}" in self.state_names:
            return self.x[:, self.state_names.index(f"cart_{name}")]
        if name in self.channel_names:
            return self.channels[name]
        raise KeyError(f"{name!r} is neither a state ({', '.join(self.state_names)}) nor a channel of the "
                       f"{self.name} series ({', '.join(self.channel_names)})")

    @property
    def gaps(self) -> np.ndarray:
        """Levitation gaps [m], shape ``(n, 4)`` (front-left, front-right, rear-left, rear-right)."""
        return np.column_stack([self.monitored(c) for c in _GAP_COLUMNS])

    @property
    def attachment_wrench(self) -> np.ndarray:
        """Wrench of the hook on the UAV [N, N m], UAV axes c about the hook, shape ``(n, 6)`` (attached)."""
        return np.column_stack([self[c] for c in _HOOK_COLUMNS])

    @property
    def height_m(self) -> np.ndarray:
        """Height of the body's pole above ``z_f = 0`` [m] (``-z_f``)."""
        return -self.x[:, STATE.index("z_f")]

    def to_csv(self) -> str:
        """CSV text: ``t_s``, the states, then the channels; one row per sample."""
        header = ["t_s", *self.state_names, *self.channel_names]
        data = np.column_stack([self.t, self.x, *[self.channels[c] for c in self.channel_names]])
        buffer = io.StringIO()
        np.savetxt(buffer, data, delimiter=",", fmt="%.12g", header=",".join(header), comments="")
        return buffer.getvalue()


@dataclass(frozen=True)
class Event:
    """One located event.

    Attributes
    ----------
    kind : EventKind
        What happened.
    phase : str
        Time series it ended (``"attached"``, ``"cart"``, ``"uav"``).
    time_s : float
        Time [s] (end of the final bracket, within ``bracket_s`` after the crossing).
    bracket_s : float
        Width of the final bracket [s].
    position_m : float
        Distance along the rails ``x_m`` of the cart's pole (``x_f`` of the UAV for UAV events) [m].
    speed_mps : float
        Speed along the rails of the cart (the UAV's speed for UAV events) [m/s].
    container : int or None
        Container index (0-3) of a rail contact.
    """

    kind: EventKind
    phase: str
    time_s: float
    bracket_s: float
    position_m: float
    speed_mps: float
    container: int | None = None

    @property
    def label(self) -> str:
        """``"rail_contact (rear-left)"``, ``"release"``, ..."""
        return self.kind.value if self.container is None else f"{self.kind.value} ({CONTAINER_NAMES[self.container]})"

    def to_dict(self) -> dict[str, Any]:
        """The event as a plain dictionary (for ``events.csv`` and ``--json``).

        """
        return {"kind": self.kind.value, "phase": self.phase, "time_s": self.time_s, "bracket_s": self.bracket_s,
                "position_m": self.position_m, "speed_mps": self.speed_mps,
                "container": None if self.container is None else CONTAINER_NAMES[self.container]}


@dataclass(frozen=True)
class Contact:
    """A rail contact: a container's gap reached zero, which stops the cart's run.

    Attributes
    ----------
    time_s : float
        Time [s].
    container_index : int
        The first container that touched (0-3).
    containers : tuple of int
        All containers that touched at that time (to the event tolerance).
    position_m : float
        Distance along the rails [m].
    speed_mps : float
        Speed along the rails [m/s].
    phase : str
        ``"attached"`` or ``"cart"``.
    """

    time_s: float
    container_index: int
    containers: tuple[int, ...]
    position_m: float
    speed_mps: float
    phase: str

    @property
    def container(self) -> str:
        """Name of the first container that touched (``"rear-left"``, ...)."""
        return CONTAINER_NAMES[self.container_index]

    def to_dict(self) -> dict[str, Any]:
        """``{time_s, container, container_index, containers, position_m, speed_mps, phase}``."""
        return {"time_s": self.time_s, "container": self.container, "container_index": self.container_index,
                "containers": [CONTAINER_NAMES[i] for i in self.containers], "position_m": self.position_m,
                "speed_mps": self.speed_mps, "phase": self.phase}

    def report(self) -> str:
        """One line for a person: when, which container, where and how fast."""
        names = ", ".join(f"{i} ({CONTAINER_NAMES[i]})" for i in self.containers)
        return (f"rail contact at t = {self.time_s:.9f} s ({self.phase} phase): container {names} reached zero "
                f"gap at x_m = {self.position_m:.6g} m, speed {self.speed_mps:.6g} m/s along the rails")


@dataclass(frozen=True)
class LaunchResult:
    """A simulated launch (paper section 8).

    Attributes
    ----------
    config : CatapultConfig
        The configuration.
    profile : str
        What drove the motor (``"constant acceleration 19.6 m/s^2"``, ``"table thrust_N(time_s), 12 knots"``).
    options : SimulationOptions
        Numerical settings.
    attached : TimeSeries
        Cart and UAV together.
    cart : TimeSeries or None
        The cart after release (``None`` without a release).
    uav : TimeSeries or None
        The UAV in free flight after release.
    events : tuple of Event
        Every located event, in time order.
    contact : Contact or None
        The rail contact, when one stopped the run.
    model : AttachmentModel
        The attached phase's formulation (``rigid`` or ``two-body``).
    control : ControlRecord or None
        The samples of the launch controller, when one flew the motor (:mod:`catapult.simulate.closed_loop`).
    """

    config: CatapultConfig
    profile: str
    options: SimulationOptions
    attached: TimeSeries
    cart: TimeSeries | None
    uav: TimeSeries | None
    events: tuple[Event, ...]
    contact: Contact | None
    model: AttachmentModel = AttachmentModel.RIGID
    control: ControlRecord | None = None

    def event(self, kind: EventKind) -> Event | None:
        """The first event of ``kind``, if any.

        Parameters
        ----------
        kind : EventKind
            The kind of event.
        """
        return next((e for e in self.events if e.kind is kind), None)

    @property
    def release(self) -> Event | None:
        """The release event, if the UAV was released."""
        return self.event(EventKind.RELEASE)

    @property
    def exit_code(self) -> int:
        """:attr:`~catapult.errors.ExitCode.OK` when the UAV was released and the cart stopped on the track;
        :attr:`~catapult.errors.ExitCode.REFUSED` otherwise (rail contact, overrun, no release, time limit): the
        physics says no."""
        s = self.summary
        good = s["outcome"] == LaunchOutcome.STOPPED and s["uav_outcome"] == UavOutcome.FLYING
        return ExitCode.OK if s["released"] and good else ExitCode.REFUSED

    @cached_property
    def summary(self) -> dict[str, Any]:
        """Scalar results, keys :data:`SUMMARY_KEYS` (``None`` where a quantity does not exist in this run).

        - ``peak_accel_g``: the largest along-track acceleration magnitude of the attached pair in the powered
          section, in standard gravities (:data:`catapult.contract.model.STANDARD_GRAVITY_MPS2`, the "g" of every limit;
          ``max_thrust_N`` likewise: braking is not launching);
        - ``uav_peak_accel_g``: the largest longitudinal acceleration the UAV feels (its axes c) while attached
          (powered and, if it is released late, braked), the figure to compare with
          ``uav.max_longitudinal_accel_g``; both peaks come from segments of non-zero duration only;
        - ``min_gap_m``: the smallest gap of any container over the cart's whole run (attached and alone);
        - ``pitch_at_release_rad``: the cart's pitch relative to the rails at release; ``uav_pitch_at_release_rad``
          the UAV's (relative to frame m);
        - ``uav_height_gain_1s_m``: the UAV's height 1 s after release minus its height at release (linear
          interpolation between output steps); ``uav_airspeed_at_release_mps`` its true airspeed (no wind);
        - ``min_clearance_m``: the smallest clearance between the UAV's underside (keel line and tail) and the
          cart's deck after the release (:mod:`catapult.simulate.separation`);
        - ``outcome``: ``stopped``, ``rail_contact``, ``overrun``, ``left_track`` or ``time_limit``;
          ``uav_outcome``: ``flying``, ``cart_contact`` (the UAV touched the cart after the release),
          ``ground_contact`` or ``pitch_limit``;
        - ``model``: ``rigid`` or ``two-body``; ``hook_peak_force_N``: the largest force [N] the hook carries
          while attached (segments of non-zero duration), either model;
        - two-body model only (None for the rigid one): ``hook_force_overshoot_N``, the largest excess of the
          hook's force over the one-body model's at the same state and inputs (the ringing of the hook's mode);
          ``uav_max_deflection_m`` and ``uav_max_rotation_rad``, the UAV's largest displacement and rotation on
          its cradle; the release transient: ``hook_force_at_release_N`` (the load the opening hook drops),
          ``hook_energy_at_release_J`` (its elastic energy, given back to the two bodies) and
          ``hook_speed_at_release_mps`` (the hook point's speed relative to the cradle).
        - ``release_speed_error_mps``: the release speed minus the target, the controller's
          (``target_speed_mps``) when one flew the motor, else ``launch.release_speed_mps``;
        - ``thrust_margin_used``: the largest thrust command's share of ``motor.max_force_N`` in the powered
          section (the controller's commands, or the thrust of the profile);
        - ``controller_max_compute_s``: the controller's worst computation time of one sample (None without one);
          ``controller_deadline_misses``: the samples whose computation took longer than the sample period;
          ``controller_failures``: the samples whose solver failed (the MPC's QP; 0 for the LQR; None without
          a controller).
        """
        release = self.release
        stop = self.event(EventKind.CART_STOPPED)
        gravity = STANDARD_GRAVITY_MPS2
        cart_series = [s for s in (self.attached, self.cart) if s is not None]
        gaps = np.vstack([s.gaps for s in cart_series])
        # The smallest gap and its container; containers whose minima tie to 1e-12 m (a symmetric launch) go
        # to the first in CONTAINER_NAMES order, so the label does not depend on rounding.
        lowest = gaps.min(axis=0)
        container = int(np.flatnonzero(lowest <= lowest.min() + 1e-12)[0])
        flat = int(np.argmin(gaps[:, container])) * gaps.shape[1] + container
        # Peaks come from samples of non-zero duration: a segment that starts and ends at the same instant (the
        # braking segment of a release at the end of the powered section) lasts no time, and its one sample is
        # no acceleration the pair or the UAV ever feels.
        lasting = [r for r in self.attached.runs if r.t[-1] > r.t[0]] or self.attached.runs
        powered = [r for r in lasting if r.model.kind.law is not MotorLaw.BRAKE] or lasting
        thrust = np.concatenate([r.monitored("thrust_N") for r in powered])
        accel = np.concatenate([r.monitored("accel_track_mps2") for r in powered])
        uav_accel = np.concatenate([r.monitored("uav_accel_x_mps2") for r in lasting])
        limit = self.config.motor.max_force_N
        height_gain = None
        if release is not None and self.uav is not None and self.uav.t[-1] >= release.time_s + 1.0 - 1e-9:
            height = self.uav.height_m
            height_gain = float(np.interp(release.time_s + 1.0, self.uav.t, height) - height[0])
        if self.contact is not None:
            outcome = LaunchOutcome.RAIL_CONTACT
        elif self.event(EventKind.OVERRUN) is not None:
            outcome = LaunchOutcome.OVERRUN
        elif self.event(EventKind.TRACK_START) is not None:
            outcome = LaunchOutcome.LEFT_TRACK
        elif stop is not None:
            outcome = LaunchOutcome.STOPPED
        else:
            outcome = LaunchOutcome.TIME_LIMIT
        target = self.config.launch.release_speed_mps if self.control is None else self.control.target_speed_mps
        margin = (float(np.max(np.abs(thrust))) / (limit * self.config.motor.force_factor) if self.control is None
                  else self.control.thrust_margin_used)
        summary = {
            "release_time_s": None if release is None else release.time_s,
            "release_speed_mps": None if release is None else release.speed_mps,
            "release_position_m": None if release is None else release.position_m,
            "peak_accel_g": float(np.max(np.abs(accel)) / gravity),
            "uav_peak_accel_g": float(np.max(np.abs(uav_accel)) / gravity),
            "min_gap_m": float(gaps.ravel()[flat]),
            "min_gap_container": CONTAINER_NAMES[flat % len(CONTAINER_NAMES)],
            "pitch_at_release_rad": None if release is None else float(self.attached.x[-1, STATE.index("theta")]),
            "uav_pitch_at_release_rad": None if self.uav is None else float(self.uav.x[0, STATE.index("theta")]),
            "uav_airspeed_at_release_mps": None if self.uav is None else self.uav.sample(0)["speed_mps"],
            "uav_height_gain_1s_m": height_gain,
            "min_clearance_m": None if self.separation is None else self.separation.min_clearance_m,
            "cart_stop_position_m": None if stop is None else stop.position_m,
            "cart_stop_time_s": None if stop is None else stop.time_s,
            "contact": None if self.contact is None else self.contact.to_dict(),
            "overrun": self.event(EventKind.OVERRUN) is not None,
            "released": release is not None,
            "outcome": outcome.value,
            "uav_outcome": None if (uav := self._uav_outcome()) is None else uav.value,
            "max_thrust_N": float(np.max(np.abs(thrust))),
            "thrust_saturated": bool(np.any(np.abs(thrust) >= limit * self.config.motor.force_factor * (1 - 1e-12))),
            "release_speed_error_mps": None if release is None else release.speed_mps - target,
            "thrust_margin_used": margin,
            "controller_max_compute_s": None if self.control is None else self.control.max_compute_s,
            "controller_deadline_misses": None if self.control is None else self.control.deadline_misses,
            "controller_failures": None if self.control is None else self.control.failures,
            "integrator": self.options.integrator.value,
            "model": self.model.value,
            "hook_peak_force_N": float(np.max(np.concatenate([r.monitored("hook_force_N") for r in lasting]))),
            **self._two_body_summary(lasting),
        }
        return {key: _plain(summary[key]) for key in SUMMARY_KEYS}

    def _two_body_summary(self, lasting: list[SegmentRun]) -> dict[str, float | None]:
        """The two-body keys: the largest values over the attached phase and the hook's state at the release."""
        if self.model is not AttachmentModel.TWO_BODY:
            return dict.fromkeys(TWO_BODY_KEYS)
        out: dict[str, float | None] = {
            key: float(np.max(np.concatenate([r.monitored(channel) for r in lasting])))
            for key, channel in _TWO_BODY_KEYS.items()}
        last = self.attached.runs[-1]
        released = self.release is not None
        for key, channel in (("hook_force_at_release_N", "hook_force_N"), ("hook_energy_at_release_J", "hook_energy_J"),
                             ("hook_speed_at_release_mps", "hook_relative_speed_mps")):
            out[key] = float(last.monitored(channel)[-1]) if released else None
        return out

    @cached_property
    def separation(self) -> Separation | None:
        """Clearance between the UAV and the cart after the release (None without both bodies)."""
        if self.uav is None or self.cart is None:
            return None
        return separation(self.config, self.cart.t, self.cart.x, self.uav.t, self.uav.x)

    def _uav_outcome(self) -> UavOutcome | None:
        if self.uav is None:
            return None
        if self.separation is not None and self.separation.touched:
            return UavOutcome.CART_CONTACT
        if self.event(EventKind.UAV_GROUND) is not None:
            return UavOutcome.GROUND_CONTACT
        if self.event(EventKind.UAV_PITCH_LIMIT) is not None:
            return UavOutcome.PITCH_LIMIT
        return UavOutcome.FLYING

    def event_table(self) -> list[dict[str, Any]]:
        """The events as rows (``kind``, ``phase``, ``time_s``, ``bracket_s``, ``position_m``, ...)."""
        return [e.to_dict() for e in self.events]

    def summary_json(self) -> str:
        """The summary as one JSON object (one line)."""
        return json.dumps(self.summary, allow_nan=False)

    def write(self, out_dir: str | os.PathLike[str]) -> list[Path]:
        """Write the time series (``attached.csv``, ``cart.csv``, ``uav.csv``), ``events.csv``, the controller's
        samples ``control.csv`` (with a controller) and ``summary.json`` into ``out_dir`` (created when missing);
        every file atomically. Returns the paths written. The figures are
        :func:`catapult.simulate.plots.save_figures`'s (figures depend on results, not back).

        Parameters
        ----------
        out_dir : str or path-like
            The folder (created when missing).
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for series in (self.attached, self.cart, self.uav):
            if series is not None:
                path = out / f"{series.name}.csv"
                write_text_atomic(path, series.to_csv())
                written.append(path)
        rows = ["kind,phase,time_s,bracket_s,position_m,speed_mps,container"]
        for e in self.events:
            d = e.to_dict()
            rows.append(",".join("" if d[k] is None else (f"{d[k]:.12g}" if isinstance(d[k], float) else str(d[k]))
                                 for k in ("kind", "phase", "time_s", "bracket_s", "position_m", "speed_mps",
                                           "container")))
        write_text_atomic(out / "events.csv", "\n".join(rows) + "\n")
        if self.control is not None:
            write_text_atomic(out / "control.csv", self.control.to_csv())
            written.append(out / "control.csv")
        write_text_atomic(out / "summary.json", json.dumps(self.summary, indent=1, allow_nan=False) + "\n")
        written += [out / "events.csv", out / "summary.json"]
        return written


def _plain(value: Any) -> Any:
    """NumPy scalars to Python ones (for JSON)."""
    if isinstance(value, np.generic):
        return value.item()
    return value
