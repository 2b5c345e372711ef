"""The powered launch with a sampled controller in the loop: zero-order hold, latency, events inside a sample.

A launch controller (:mod:`catapult.control`, or any object of the :class:`SampledController` protocol) reads
what the motor's drive measures every ``period_s`` seconds, starting at ``t = 0``, and returns a thrust command;
the command of the sample at ``t_k`` reaches the motor at ``t_k + latency_s`` and is held until the next one
arrives (zero-order hold). Until the first command arrives the motor holds the rest state's holding thrust.

The plant is the attached pair's full 6-DOF model (``cart_ode``) of the ``PAIR_POWERED`` segment, its motor
driven by :class:`~catapult.simulate.thrust.HeldThrust`: every interval of constant command is one call of
the segment's compiled ``held_step`` (fixed-step classical Runge-Kutta over the interval, with the event
functions at its end), its events (rail contact, release, end of the powered section) located inside the
interval to ``SimulationOptions.event_time_tol_s`` by re-integrating from the interval's start. One call per
interval from Python: an adaptive integrator restarted at every sample cost about 1 ms per sample (a CVODES
restart), the compiled step a few microseconds. The samples make one
:class:`~catapult.simulate.engine.SegmentRun` with the command held over each interval (``held_N``), so the
attached time series and its channels (thrust, gaps, loads) are those of the commands actually held; after the
release the launch goes on as without a controller (the cart alone, the UAV).

The measurement handed to the controller is the truth at the sample (track position and speed of the encoder,
the four gaps); a controller adds its own sensor noise. Its computation time per sample is measured around
:meth:`SampledController.command` (``time.perf_counter``); a controller with a solver counts the samples it
failed in a ``failures`` attribute, which the record keeps (``summary["controller_failures"]``).
"""

from __future__ import annotations

import io
import time
from collections import deque
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import casadi as ca
import numpy as np

from catapult.contract.model import CONTAINERS, STATE
from catapult.simulate.engine import LocatedEvent, SegmentRun
from catapult.simulate.errors import InputRejected, SimulationError
from catapult.simulate.events import EventSpec, crossed, locate_crossing
from catapult.simulate.segments import SegmentModel
from catapult.simulate.thrust import HELD_THRUST, LAUNCH_VECTOR

__all__ = ["ControlRecord", "Measurement", "SampledController", "check_controller", "run_closed_loop"]

_HELD = LAUNCH_VECTOR.index(HELD_THRUST)
_GAP_CHANNELS = tuple(f"gap_{c.tag}_m" for c in CONTAINERS)


@dataclass(frozen=True)
class Measurement:
    """What the launcher's drive sees at one sample (the truth; a controller adds its own sensor noise).

    Attributes
    ----------
    time_s : float
        Sample time [s].
    position_m : float
        Distance of the cart's pole along the rails ``x_m`` from its rest position [m] (the encoder).
    speed_mps : float
        Its speed along the rails [m/s].
    gaps_m : tuple of float
        The four levitation gaps [m], containers in ``CONTAINERS`` order.
    """

    time_s: float
    position_m: float
    speed_mps: float
    gaps_m: tuple[float, float, float, float]


@runtime_checkable
class SampledController(Protocol):
    """A discrete launch controller: what :func:`catapult.simulate.simulate_launch` accepts as ``controller``.

    Attributes
    ----------
    period_s : float
        Sample period [s].
    latency_s : float
        Delay from a sample to the application of its command [s].
    target_speed_mps : float
        The release speed it aims at [m/s] (``summary["release_speed_error_mps"]`` is measured against it).
    """

    period_s: float
    latency_s: float
    target_speed_mps: float

    def start(self, holding_thrust_N: float) -> None:
        """Reset before a launch (noise stream, the slew limiter's memory).

        Parameters
        ----------
        holding_thrust_N : float
            The thrust held at rest [N], the command before the first.
        """

    def command(self, measurement: Measurement) -> float:
        """The thrust command [N] for one sample, within the motor's force and slew limits.

        Parameters
        ----------
        measurement : Measurement
            The truth at the sample.
        """


def check_controller(controller: object) -> SampledController:
    """``controller`` if it is a :class:`SampledController` with a period and latency it can keep.

    Parameters
    ----------
    controller : object
        The candidate.

    Raises
    ------
    InputRejected
        Naming the missing method or the bad period or latency.
    """
    if not isinstance(controller, SampledController):
        raise InputRejected(f"controller = {controller!r}: expected a SampledController (period_s, latency_s, "
                            "target_speed_mps, start(), command()), such as catapult.control.LqrController",
                            field="controller")
    period, latency = controller.period_s, controller.latency_s
    if not (np.isfinite(period) and period > 0):
        raise InputRejected(f"controller.period_s = {period!r}: expected a finite number > 0 s",
                            field="control.rate_Hz")
    if not (np.isfinite(latency) and latency >= 0):
        raise InputRejected(f"controller.latency_s = {latency!r}: expected a finite number >= 0 s",
                            field="control.latency_s")
    return controller


@dataclass(frozen=True)
class ControlRecord:
    """The samples of a closed-loop launch.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s], shape ``(n,)``.
    position_m, speed_mps : numpy.ndarray
        True track position [m] and speed [m/s] at the samples.
    command_N : numpy.ndarray
        Thrust command of each sample [N] (applied ``latency_s`` later).
    compute_s : numpy.ndarray
        Wall-clock time of each :meth:`SampledController.command` call [s].
    max_force_N : float
        The motor's thrust limit ``motor.max_force_N`` [N].
    target_speed_mps : float
        The controller's target release speed [m/s].
    period_s : float
        The controller's sample period [s] (a computation longer than it missed its deadline).
    failures : int
        Samples whose solver failed, by the controller's own count (its ``failures`` attribute after the launch,
        e.g. :attr:`catapult.control.MpcController.failures`; 0 for a law without a solver).
    """

    t: np.ndarray
    position_m: np.ndarray
    speed_mps: np.ndarray
    command_N: np.ndarray
    compute_s: np.ndarray
    max_force_N: float
    target_speed_mps: float
    period_s: float
    failures: int

    @property
    def deadline_misses(self) -> int:
        """Samples whose computation took longer than the sample period."""
        return int(np.count_nonzero(self.compute_s > self.period_s))

    @property
    def thrust_margin_used(self) -> float:
        """The largest command's share of the motor's limit, ``max |command| / motor.max_force_N`` [-]."""
        return float(np.max(np.abs(self.command_N)) / self.max_force_N) if len(self.command_N) else 0.0

    def to_csv(self) -> str:
        """CSV text: ``t_s``, ``position_m``, ``speed_mps``, ``command_N``, ``compute_s``; one row per sample."""
        buffer = io.StringIO()
        np.savetxt(buffer, np.column_stack([self.t, self.position_m, self.speed_mps, self.command_N, self.compute_s]),
                   delimiter=",", fmt="%.12g", header="t_s,position_m,speed_mps,command_N,compute_s", comments="")
        return buffer.getvalue()

    @property
    def max_compute_s(self) -> float:
        """The worst computation time of one sample [s]."""
        return float(np.max(self.compute_s)) if len(self.compute_s) else 0.0


class _StepCall:
    """``held_step(t, x, launch_vector, h)`` through the buffer interface (one buffer, the loop's own)."""

    def __init__(self, fun: ca.Function, launch_vector: np.ndarray) -> None:
        self._buffer, self._eval = fun.buffer()
        self._t, self._x, self._h = np.zeros(1), np.zeros(fun.nnz_in(1)), np.zeros(1)
        self.vector = np.array(launch_vector, dtype=float)
        self._out = np.zeros(fun.nnz_out(0))
        for i, arr in enumerate((self._t, self._x, self.vector, self._h)):
            self._buffer.set_arg(i, memoryview(arr))
        self._buffer.set_res(0, memoryview(self._out))

    def __call__(self, t: float, x: np.ndarray, h: float) -> np.ndarray:
        self._t[0], self._h[0] = t, h
        self._x[:] = x
        self._eval()
        return self._out.copy()


def run_closed_loop(model: SegmentModel, launch_vector: np.ndarray, x0: np.ndarray, controller: SampledController, *,
                    holding_thrust_N: float, t_limit: float, xtol: float) -> tuple[SegmentRun, ControlRecord]:
    """The powered pair under ``controller`` from ``(0, x0)`` until an event of ``model`` or ``t_limit`` [s].

    Every interval of constant command is one call of the segment's compiled ``held_step`` (classical
    Runge-Kutta, :data:`~catapult.simulate.segments.HELD_RK4_STEPS` steps); the event functions are compared at
    its ends and a crossing is located inside it by re-integrating from its start
    (:func:`~catapult.simulate.events.locate_crossing`, to ``xtol``).

    Parameters
    ----------
    model : SegmentModel
        The ``PAIR_POWERED`` segment driven by :class:`~catapult.simulate.thrust.HeldThrust`.
    launch_vector : numpy.ndarray
        The launch vector (its held thrust is set for every interval).
    x0 : numpy.ndarray
        Start state (12).
    controller : SampledController
        The controller.
    holding_thrust_N : float
        The command the motor holds until the first one arrives [N].
    t_limit : float
        Time limit [s].
    xtol : float
        Width of the final bracket of a located event [s].

    Returns
    -------
    run : SegmentRun
        The samples at the ends of the intervals, with the command held over each (``held_N``); its event
        (``None`` at the time limit).
    record : ControlRecord
        The controller's samples.

    Raises
    ------
    SimulationError
        A state that is not finite (the message says when).
    """
    if model.held_step is None:
        raise TypeError(f"the {model.kind.name} segment has no held_step: expected one driven by HeldThrust")
    period, latency = controller.period_s, controller.latency_s
    names = model.channel_names
    i_pos, i_speed = names.index("x_track_m"), names.index("v_track_mps")
    i_gaps = [names.index(n) for n in _GAP_CHANNELS]
    n_x, n_events = STATE.size, len(model.events)
    directions = np.array([int(spec.direction) for spec in model.events])
    step = _StepCall(model.held_step, launch_vector)
    controller.start(holding_thrust_N)
    pending: deque[tuple[float, float]] = deque()
    applied = float(holding_thrust_N)
    t, x = 0.0, np.asarray(x0, dtype=float)
    step.vector[_HELD] = applied
    v = model.monitor_at(t, x, step.vector)
    times, states, values, held = [t], [x], [v], [applied]
    rows: list[tuple[float, float, float, float, float]] = []
    event: LocatedEvent | None = None
    k = 0
    while event is None and t < t_limit:
        t_k = k * period
        row = model.channel_table(np.array([t_k]), x[None, :], step.vector)[0]
        measurement = Measurement(t_k, float(row[i_pos]), float(row[i_speed]),
                                  tuple(float(row[i]) for i in i_gaps))  # type: ignore[arg-type]
        start = time.perf_counter()
        command = float(controller.command(measurement))
        elapsed = time.perf_counter() - start
        rows.append((t_k, measurement.position_m, measurement.speed_mps, command, elapsed))
        pending.append((t_k + latency, command))
        t_next = min((k + 1) * period, t_limit)
        while event is None and t < t_next:
            while pending and pending[0][0] <= t + 1e-12 * max(1.0, t):
                applied = pending.popleft()[1]
            t_end = min(t_next, pending[0][0]) if pending else t_next
            step.vector[_HELD] = applied
            out = step(t, x, t_end - t)
            x_end, v_end = out[:n_x], out[n_x:]
            if not np.all(np.isfinite(x_end)):
                bad = ", ".join(STATE.columns[i] for i in np.flatnonzero(~np.isfinite(x_end)))
                raise SimulationError(f"non-finite state in the closed-loop attached phase in the interval from t = "
                                      f"{t:.9g} s to t = {t_end:.9g} s: {bad} not finite",
                                      phase="attached", time_s=t, states=tuple(bad.split(", ")))
            hits = crossed(v[:n_events], v_end[:n_events], directions)
            if hits.any():
                event = _locate(model, step, t, x, v, t_end, x_end, v_end, hits, xtol)
                x_end = event.state
                v_end = model.monitor_at(event.time_s, x_end, step.vector)
                t_end = event.time_s
            times.append(t_end)
            states.append(x_end)
            values.append(v_end)
            held.append(applied)
            t, x, v = t_end, x_end, v_end
        k += 1
    monitor = np.array(values)
    labels = [spec.label for spec in model.events]
    end = dict(zip(labels, (float(g) for g in monitor[-1, :n_events]), strict=True))
    base = np.array(launch_vector, dtype=float)
    run = SegmentRun(model, base, np.array(times), np.array(states), monitor, event, end, np.array(held))
    return run, _record(rows, launch_vector, controller)


def _locate(model: SegmentModel, step: _StepCall, t_a: float, x_a: np.ndarray, v_a: np.ndarray, t_b: float,
            x_b: np.ndarray, v_b: np.ndarray, hits: np.ndarray, xtol: float) -> LocatedEvent:
    """The earliest crossing among ``hits`` inside the interval ``[t_a, t_b]`` (its command in ``step``)."""
    found: list[tuple[float, float, EventSpec, np.ndarray]] = []
    n_x = STATE.size
    for i in np.flatnonzero(hits):

        def fun(tau: float, i: int = i) -> tuple[float, np.ndarray]:
            out = step(t_a, x_a, tau)
            return float(out[n_x + i]), out[:n_x]

        hit = locate_crossing(fun, t_b - t_a, float(v_a[i]), float(v_b[i]), x_b, xtol=xtol)
        found.append((hit.after, hit.after - hit.before, model.events[i], hit.state))
    found.sort(key=lambda item: item[0])
    first = found[0]
    specs = tuple(spec for after, _, spec, _ in found if after - first[0] <= xtol)
    return LocatedEvent(specs, t_a + first[0], first[1], first[3])


def _record(rows: list[tuple[float, float, float, float, float]], launch_vector: np.ndarray,
            controller: SampledController) -> ControlRecord:
    table = np.array(rows, dtype=float).reshape(-1, 5)
    return ControlRecord(table[:, 0], table[:, 1], table[:, 2], table[:, 3], table[:, 4],
                         float(launch_vector[LAUNCH_VECTOR.index("motor.max_force_N")]),
                         float(controller.target_speed_mps), float(controller.period_s),
                         int(getattr(controller, "failures", 0)))
