"""Integration of one segment on a fixed output grid, with event location and failure reports.

Each integrator call integrates the output steps up to the earliest crossing that the foreseen event functions'
second-order Taylor expansions predict (:func:`catapult.simulate.events.predicted_crossing`, with a margin),
or up to the time limit, in multiples of ``SimulationOptions.chunk_steps`` and at most
``SimulationOptions.max_chunk_steps`` (every call restarts the solver, so few long calls are cheapest; the
prediction only sizes the calls and never decides an event). After each call the event functions are
evaluated at every step end; the first step where one changes sign (in its
direction) is re-integrated from its start over a fraction ``tau`` of it until the crossing time is
bracketed to ``event_time_tol_s`` (:func:`catapult.simulate.events.locate_crossing`). The segment then
ends there: every event of a segment is terminal (the launch logic decides what follows).

A call that fails (the solver gives up, typically because the state diverges) is redone one step at a
time, so that an event before the failure is still found and the failure is reported for the exact step.
A state that is not finite stops the run with a :class:`~catapult.simulate.errors.SimulationError` naming
the phase, the step and the states.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from catapult.contract.model import STATE, TWO_BODY_STATE
from catapult.simulate.errors import SimulationError
from catapult.simulate.events import EventSpec, crossed, hermite_root, locate_crossing, predicted_crossing
from catapult.simulate.integrators import IntegratorFailure
from catapult.simulate.segments import SegmentModel
from catapult.simulate.thrust import HELD_THRUST, LAUNCH_VECTOR

__all__ = ["PREDICTION_MARGIN", "STATE_NAMES", "LocatedEvent", "SegmentRun", "run_segment", "state_names"]

#: Relative margin on a predicted crossing time when sizing an integrator call: a call that ends just short
#: of the crossing costs a second call (a solver restart), one a little past it only the discarded steps.
PREDICTION_MARGIN = 0.05

_HELD = LAUNCH_VECTOR.index(HELD_THRUST)

#: Names and units of the 12 states (:data:`catapult.contract.model.STATE` order): ``"x_f_m"``, ..., ``"R_radps"``.
STATE_NAMES: tuple[str, ...] = STATE.columns


def state_names(size: int) -> tuple[str, ...]:
    """The column names of a state of ``size`` entries.

    Parameters
    ----------
    size : int
        12 for one body (:data:`STATE_NAMES`), 24 for the two-body state
        (:data:`catapult.contract.model.TWO_BODY_STATE`: ``"cart_x_f_m"``, ..., ``"uav_R_radps"``).
    """
    return TWO_BODY_STATE.columns if size == TWO_BODY_STATE.size else STATE_NAMES


@dataclass(frozen=True)
class LocatedEvent:
    """The event that ended a segment.

    Attributes
    ----------
    specs : tuple of EventSpec
        The event functions that crossed at this time (more than one when they coincide to the tolerance,
        e.g. the two rear containers of a symmetric cart).
    time_s : float
        Time [s]: the end of the final bracket, on the far side of the crossing.
    bracket_s : float
        Width of the final bracket [s].
    state : numpy.ndarray
        State at ``time_s``.
    """

    specs: tuple[EventSpec, ...]
    time_s: float
    bracket_s: float
    state: np.ndarray

    @property
    def spec(self) -> EventSpec:
        """The first of :attr:`specs`."""
        return self.specs[0]


@dataclass(frozen=True)
class SegmentRun:
    """The samples of one segment and how it ended.

    Attributes
    ----------
    model : SegmentModel
        The segment's functions.
    launch_vector : numpy.ndarray
        The launch vector it ran with.
    t : numpy.ndarray
        Times [s], shape ``(n,)``: the start, the output grid, and the event time (when one ended it).
    x : numpy.ndarray
        States, shape ``(n, 12)`` (``(n, 24)`` for the two-body model).
    monitor : numpy.ndarray
        Monitor values at the samples, shape ``(n, len(model.monitor_names))`` (event functions first).
    event : LocatedEvent or None
        The event that ended it; ``None`` when it reached its time limit.
    end_values : dict
        Event function values at the end, by :attr:`EventSpec.label` (a following segment compares its
        own values at its start with these, so a crossing at the junction is not missed).
    held_N : numpy.ndarray or None
        A closed loop's run only (:mod:`catapult.simulate.closed_loop`): the thrust command held over the
        interval ending at each sample (the first sample: the command at the start), shape ``(n,)``; the
        channels of a sample are evaluated with it in the launch vector.
    """

    model: SegmentModel
    launch_vector: np.ndarray
    t: np.ndarray
    x: np.ndarray
    monitor: np.ndarray
    event: LocatedEvent | None
    end_values: dict[str, float]
    held_N: np.ndarray | None = None

    def channel_table(self, start: int = 0, stop: int | None = None, *, derived: bool = False) -> np.ndarray:
        """The output channels (``derived``: those of ``model.derived_names``) at the samples ``start:stop``,
        one row each; with :attr:`held_N`, each run of equal commands evaluated with its command.

        Parameters
        ----------
        start, stop : int
            The samples (a slice).
        derived : bool
            Only the channels of ``model.derived_names``.
        """
        table = self.model.derived_table if derived else self.model.channel_table
        t, x = self.t[start:stop], self.x[start:stop]
        if self.held_N is None:
            return table(t, x, self.launch_vector)
        held = self.held_N[start:stop]
        edges = [0, *(np.flatnonzero(np.diff(held)) + 1).tolist(), len(held)]
        parts = []
        for a, b in itertools.pairwise(edges):
            vector = self.launch_vector.copy()
            vector[_HELD] = held[a]
            parts.append(table(t[a:b], x[a:b], vector))
        return np.vstack(parts) if parts else table(t, x, self.launch_vector)

    def monitored(self, name: str) -> np.ndarray:
        """The monitor values named ``name`` at every sample, or a channel of the model's ``derived_names``
        (evaluated over the samples at the first request, then kept).

        Parameters
        ----------
        name : str
            A name of the segment model's ``monitor_names`` or ``derived_names``.
        """
        if name in self.model.monitor_names:
            return self.monitor[:, self.model.monitor_names.index(name)]
        if name in self.model.derived_names:
            return self._derived[:, self.model.derived_names.index(name)]
        raise KeyError(f"{name!r} is not recorded by the {self.model.kind.name} segment (monitored: "
                       f"{', '.join(self.model.monitor_names + self.model.derived_names)})")

    @cached_property
    def _derived(self) -> np.ndarray:
        return self.channel_table(derived=True)


class _Runner:
    """State of one :func:`run_segment` call."""

    def __init__(self, model: SegmentModel, launch_vector: np.ndarray, t0: float, x0: np.ndarray, dt: float, xtol: float
                 ) -> None:
        self.model, self.dt, self.xtol = model, dt, xtol
        # A copy: the point calls keep a launch vector until they are given another object, so a caller's
        # array changed in place between two runs must not reach them as the same object.
        self.launch_vector = np.array(launch_vector, dtype=float)
        self.t0 = t0
        self.n_events = len(model.events)
        self.directions = np.array([int(s.direction) for s in model.events])
        self.foreseen = np.flatnonzero([s.kind.foreseen for s in model.events])
        x0 = np.asarray(x0, dtype=float)
        v0 = model.monitor_at(t0, x0, self.launch_vector)
        # Samples in blocks (concatenated at the end) and the last one.
        self.blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = [(np.array([t0]), x0[None, :], v0[None, :])]
        self.t_last, self.x_last, self.v_last = t0, x0, v0
        self.steps = 0  # output steps done since t0

    def append(self, times: np.ndarray, states: np.ndarray, values: np.ndarray) -> None:
        """Keep samples (in time order, after the last one)."""
        if len(times):
            self.blocks.append((times, states, values))
            self.t_last, self.x_last, self.v_last = float(times[-1]), states[-1], values[-1]

    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All samples kept: times, states, monitor values."""
        return tuple(np.concatenate(parts) for parts in zip(*self.blocks, strict=True))  # type: ignore[return-value]

    @property
    def phase(self) -> str:
        return self.model.kind.phase

    def fail_non_finite(self, t_prev: float, x_prev: np.ndarray, t_bad: float, x_bad: np.ndarray) -> None:
        names = state_names(x_bad.size)
        bad = tuple(names[i] for i in np.flatnonzero(~np.isfinite(x_bad)))
        rhs = np.array(self.model.rhs(t_prev, x_prev, self.launch_vector), dtype=float).ravel()
        rhs_bad = [names[i] for i in np.flatnonzero(~np.isfinite(rhs))]
        hint = f"; the derivatives of {', '.join(rhs_bad)} are already not finite there" if rhs_bad else ""
        raise SimulationError(
            f"non-finite state in the {self.phase} phase ({self.model.kind.name}) in the step from t = "
            f"{t_prev:.9g} s to t = {t_bad:.9g} s: {', '.join(bad)} not finite (last finite state at t = "
            f"{t_prev:.9g} s: {_describe(x_prev)}{hint})",
            phase=self.phase, time_s=t_prev, states=bad)

    def fail_solver(self, t_prev: float, x_prev: np.ndarray, tau: float, exc: IntegratorFailure) -> None:
        status = exc.status or "failure"
        raise SimulationError(
            f"{self.model.integrator.settings.kind.value} failed in the {self.phase} phase "
            f"({self.model.kind.name}) in the step from t = {t_prev:.9g} s to t = {t_prev + tau:.9g} s: "
            f"{status} ({exc}); state at the step start: {_describe(x_prev)}",
            phase=self.phase, time_s=t_prev, status=exc.status)

    def locate(self, t_a: float, x_a: np.ndarray, g_a: np.ndarray, t_b: float, x_b: np.ndarray,
               g_b: np.ndarray, hits: np.ndarray) -> LocatedEvent:
        """Locate the earliest crossing among ``hits`` inside the step ``[t_a, t_b]``."""
        h = t_b - t_a
        rate_a = self.model.event_rates_at(t_a, x_a, self.launch_vector)
        rate_b = self.model.event_rates_at(t_b, x_b, self.launch_vector)
        found: list[tuple[float, float, EventSpec, np.ndarray]] = []
        for i in np.flatnonzero(hits):

            def fun(tau: float, i: int = i) -> tuple[float, np.ndarray]:
                try:
                    x = self.model.integrator.step(t_a, x_a, self.launch_vector, tau)
                except IntegratorFailure as exc:
                    self.fail_solver(t_a, x_a, tau, exc)
                if not np.all(np.isfinite(x)):
                    self.fail_non_finite(t_a, x_a, t_a + tau, x)
                return float(self.model.monitor_at(t_a + tau, x, self.launch_vector)[i]), x

            guess = hermite_root(h, g_a[i], g_b[i], rate_a[i], rate_b[i])
            hit = locate_crossing(fun, h, g_a[i], g_b[i], x_b, xtol=self.xtol, guess=guess)
            found.append((hit.after, hit.after - hit.before, self.model.events[i], hit.state))
        found.sort(key=lambda item: item[0])
        first = found[0]
        specs = tuple(spec for after, _, spec, _ in found if after - first[0] <= self.xtol)
        return LocatedEvent(specs, t_a + first[0], first[1], first[3])

    def accept(self, times: np.ndarray, states: np.ndarray, values: np.ndarray) -> LocatedEvent | None:
        """Take integrated samples and their monitor values; stop at the first crossing (returned) or at a
        non-finite state."""
        finite = np.isfinite(states).all(axis=1)
        n_ok = len(times) if finite.all() else int(np.argmin(finite))
        if n_ok:
            values = values[:n_ok]
            g = values[:, : self.n_events]
            hits = np.empty(g.shape, dtype=bool)
            hits[0] = crossed(self.v_last[: self.n_events], g[0], self.directions)
            hits[1:] = crossed(g[:-1], g[1:], self.directions)
            rows = np.flatnonzero(hits.any(axis=1))
            if rows.size:
                j = int(rows[0])
                t_a, x_a, g_a = ((self.t_last, self.x_last, self.v_last[: self.n_events]) if j == 0 else
                                 (float(times[j - 1]), states[j - 1], g[j - 1]))
                event = self.locate(t_a, x_a, g_a, float(times[j]), states[j], g[j], hits[j])
                self.append(times[:j], states[:j], values[:j])
                return event
            self.append(times[:n_ok], states[:n_ok], values)
        if n_ok < len(times):
            self.fail_non_finite(self.t_last, self.x_last, float(times[n_ok]), states[n_ok])
        return None

    def horizon(self, remaining: int) -> int:
        """Output steps of the next call: to the predicted crossing of the events that end a segment in the
        normal course of a launch (:attr:`~catapult.simulate.events.EventKind.foreseen`), with
        :data:`PREDICTION_MARGIN` and one step more; at most ``remaining`` and the integrator's longest call,
        at least one."""
        longest = min(remaining, self.model.integrator.max_steps)
        if not self.foreseen.size:
            return longest
        trend = self.model.event_rates_at(self.t_last, self.x_last, self.launch_vector)
        i = self.foreseen
        ahead = predicted_crossing(self.v_last[i], trend[i], trend[self.n_events + i], self.directions[i])
        if not ahead < longest * self.dt:
            return longest
        return max(1, min(longest, int(np.ceil(ahead * (1.0 + PREDICTION_MARGIN) / self.dt)) + 1))

    def chunk(self, n: int, remaining: int) -> LocatedEvent | None:
        """Integrate at least ``n <= remaining`` output steps and keep those of the call
        (:meth:`~catapult.simulate.integrators.TimeScaledIntegrator.call_steps`) up to ``remaining``; redo
        ``n`` steps one by one when the call fails."""
        t_c, x_c = self.t_last, self.x_last
        try:
            states, values = self.model.integrator.grid(t_c, x_c, self.launch_vector, self.dt, n)
        except IntegratorFailure:
            times = self.t0 + (self.steps + np.arange(1, n + 1)) * self.dt
            for k in range(n):
                event = self.single(float(times[k]))
                if event is not None:
                    return event
            self.steps += n
            return None
        n = min(len(states), remaining)
        times = self.t0 + (self.steps + np.arange(1, n + 1)) * self.dt
        self.steps += n
        return self.accept(times, states[:n], values[:n])

    def single(self, t_next: float) -> LocatedEvent | None:
        """One step from the last sample to ``t_next``."""
        t_k, x_k = self.t_last, self.x_last
        try:
            x_next = self.model.integrator.step(t_k, x_k, self.launch_vector, t_next - t_k)
        except IntegratorFailure as exc:
            self.fail_solver(t_k, x_k, t_next - t_k, exc)
        if np.all(np.isfinite(x_next)):
            values = self.model.monitor_at(t_next, x_next, self.launch_vector)[None, :]
        else:
            values = np.full((1, len(self.model.monitor_names)), np.nan)
        return self.accept(np.array([t_next]), x_next[None, :], values)



def _describe(x: np.ndarray) -> str:
    return ", ".join(f"{name} = {value:.6g}" for name, value in zip(state_names(x.size), x, strict=True))


def run_segment(model: SegmentModel, launch_vector: np.ndarray, t0: float, x0: np.ndarray, *, t_limit: float, dt: float,
                xtol: float, carried: Mapping[str, float] | None = None) -> SegmentRun:
    """Integrate a segment from ``(t0, x0)`` until an event or ``t_limit`` [s].

    Parameters
    ----------
    model : SegmentModel
        The segment.
    launch_vector : numpy.ndarray
        Launch vector.
    t0 : float
        Start time [s].
    x0 : numpy.ndarray
        Start state (12, or 24 for the two-body model).
    t_limit : float
        Time limit [s]; the last step is shortened to end there.
    dt : float
        Output step [s].
    xtol : float
        Width of the final bracket of a located event [s].
    carried : mapping, optional
        Event function values at the end of the previous segment, by label: a function that changes sign
        between those and its value at ``t0`` (a jump of the thrust at the junction) fires at ``t0``.

    Raises
    ------
    SimulationError
        On an integrator failure or a non-finite state (the message says where).
    """
    runner = _Runner(model, launch_vector, t0, x0, dt, xtol)
    if carried:
        labels = [s.label for s in model.events]
        before = np.array([carried.get(label, np.nan) for label in labels])
        hits = crossed(before, runner.v_last[: runner.n_events], runner.directions)
        if hits.any():
            specs = tuple(s for s, hit in zip(model.events, hits, strict=True) if hit)
            event = LocatedEvent(specs, t0, 0.0, runner.x_last)
            return _finished(runner, event)
    total = int(np.floor((t_limit - t0) / dt * (1 + 1e-12)))
    while runner.steps < total:
        remaining = total - runner.steps
        event = runner.chunk(runner.horizon(remaining), remaining)
        if event is not None:
            return _finished(runner, event)
    event = runner.single(t_limit) if t_limit - runner.t_last > 1e-12 * max(1.0, abs(t_limit)) else None
    return _finished(runner, event)


def _finished(runner: _Runner, event: LocatedEvent | None) -> SegmentRun:
    model = runner.model
    if event is not None and event.time_s > runner.t_last:
        runner.append(np.array([event.time_s]), event.state[None, :],
                      model.monitor_at(event.time_s, event.state, runner.launch_vector)[None, :])
    times, states, values = runner.samples()
    labels = [s.label for s in model.events]
    end = dict(zip(labels, (float(v) for v in values[-1][: runner.n_events]), strict=True))
    return SegmentRun(model, runner.launch_vector, times, states, values, event, end)
