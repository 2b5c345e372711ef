"""Launch simulation of the catapult (paper section 8): integrators, events, the two bodies after release.

Quick start::

    from catapult.simulate import simulate_launch
    result = simulate_launch()            # default catapult, the paper's constant acceleration
    result.summary["release_speed_mps"]
    result.write("out/simulate")          # CSV time series, events, summary
    save_figures(result, "out/simulate")  # the figures (from catapult.simulate.plots import save_figures)

Modules: :mod:`~catapult.simulate.thrust` (motor and UAV thrust as CasADi expressions),
:mod:`~catapult.simulate.integrators` (time-scaled CasADi integrators), :mod:`~catapult.simulate.events`
(event functions, root finding), :mod:`~catapult.simulate.segments` (bodies, motor laws, outputs),
:mod:`~catapult.simulate.engine` (one segment on the output grid), :mod:`~catapult.simulate.launch` (the
phases), :mod:`~catapult.simulate.checks` (rejections before integrating), :mod:`~catapult.simulate.result`
(results, CSV), :mod:`~catapult.simulate.vibration` (the rails' ripple: gap spectra, mode crossings),
:mod:`~catapult.simulate.plots` (figures), :mod:`~catapult.cli.simulate` (``catapult simulate``).
"""

from catapult.simulate.errors import InputRejected, SimulationError
from catapult.simulate.events import CONTAINER_NAMES, EventKind
from catapult.simulate.launch import initial_state, simulate_launch
from catapult.simulate.options import IntegratorKind, SimulationOptions
from catapult.simulate.result import SUMMARY_KEYS, Contact, Event, LaunchOutcome, LaunchResult, TimeSeries, UavOutcome
from catapult.simulate.thrust import ConstantAcceleration

__all__ = [
    "CONTAINER_NAMES",
    "SUMMARY_KEYS",
    "ConstantAcceleration",
    "Contact",
    "Event",
    "EventKind",
    "InputRejected",
    "IntegratorKind",
    "LaunchOutcome",
    "LaunchResult",
    "SimulationError",
    "SimulationOptions",
    "TimeSeries",
    "UavOutcome",
    "initial_state",
    "simulate_launch",
]
