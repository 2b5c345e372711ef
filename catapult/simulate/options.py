"""Numerical settings of a launch simulation: which integrator, tolerances, output grid, horizons."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from enum import StrEnum

from catapult.contract.enums import coerce
from catapult.simulate.errors import InputRejected

__all__ = ["AttachmentModel", "IntegratorKind", "SimulationOptions"]


class AttachmentModel(StrEnum):
    """How the attached phase models the UAV on the cart (``simulate_launch(model=...)``).

    Attributes
    ----------
    RIGID
        The paper's formulation: cart and UAV as one rigid body (``cart_ode``); the hook's wrench is computed
        from the UAV's own equations (``attachment_wrench``).
    TWO_BODY
        The second formulation of section 6: each body with its own momentum laws, joined by the compliant
        hook (``two_body_ode``); the hook's wrench is its spring-damper load, and the release opens it.
    """

    RIGID = "rigid"
    TWO_BODY = "two-body"


class IntegratorKind(StrEnum):
    """CasADi integrator plugin used for every phase.

    Attributes
    ----------
    CVODES
        SUNDIALS CVODES (the default): variable-order Adams-Moulton with functional iterations, the method
        for non-stiff problems (the default catapult's fastest mode, ~35 rad/s, is resolved by accuracy
        long before stability); with ``SimulationOptions.stiff``, variable-order BDF with Newton iterations.
    IDAS
        SUNDIALS IDAS, the DAE solver (variable-order BDF, Newton), on the same explicit ODE.
    RK
        Classical fixed-step Runge-Kutta (order 4), ``SimulationOptions.fixed_substeps`` steps per output step.
    COLLOCATION
        Fixed-step Legendre collocation (degree 3, order 6), same steps as ``RK``.
    """

    CVODES = "cvodes"
    IDAS = "idas"
    RK = "rk"
    COLLOCATION = "collocation"

    @property
    def adaptive(self) -> bool:
        """True for the variable-step solvers, whose accuracy is set by ``rtol`` and ``atol``."""
        return self in (IntegratorKind.CVODES, IntegratorKind.IDAS)


@dataclass(frozen=True)
class SimulationOptions:
    """Numerical settings of :func:`catapult.simulate.simulate_launch`.

    Attributes
    ----------
    integrator : IntegratorKind
        Integrator of every phase.
    rtol, atol : float
        Relative and absolute tolerances of the adaptive integrators [-, state units].
    output_step_s : float
        Output grid [s]: the integrator reports the state every step and the event functions are checked
        there; a sign change is then located by root finding to ``event_time_tol_s``.
    fixed_substeps : int
        Integration steps per output step of the fixed-step integrators (``rk``, ``collocation``).
    chunk_steps : int
        Output steps of the shortest integrator call; every call integrates a multiple of it (or
        ``max_chunk_steps``), one integrator being built per length used (:mod:`catapult.simulate.integrators`).
    max_chunk_steps : int
        Most output steps of one integrator call. A call integrates to the earliest crossing the event
        functions predict (:func:`~catapult.simulate.events.predicted_crossing`), or to the time limit,
        rounded up to a multiple of ``chunk_steps`` and at most this; what it integrates past an event is
        discarded.
    stiff : bool
        CVODES with BDF and Newton iterations instead of Adams (for stiff configurations, e.g. very large
        levitation damping).
    event_time_tol_s : float
        Width of the final bracket of every located event [s].
    uav_flight_time_s : float
        Duration of the UAV's free flight after release [s] (at least 1 s gives ``uav_height_gain_1s_m``).
    max_attached_time_s, max_cart_time_s : float
        Time limits of the attached phase and of the cart's run after release [s].
    jit : bool
        Compile the integrators' functions to C with the system compiler (CasADi ``jit``, ``shell``
        compiler) in every process, instead of the compiled-function cache.
    compiled : bool, optional
        Run the segments' functions compiled (:mod:`catapult.runtime.compiled`: built once per segment into the
        cache, loaded in milliseconds afterwards): the integrators' right-hand side and its Jacobian, the
        event monitor, the channels. Segments driven by a profile table run on CasADi's virtual machine
        (the table is part of their expressions; compiling each table would cost more than it saves).
        ``False`` runs everything on the virtual machine (debugging); the default follows
        ``CATAPULT_COMPILE``.
    """

    integrator: IntegratorKind = IntegratorKind.CVODES
    rtol: float = 1e-8
    atol: float = 1e-10
    output_step_s: float = 1e-3
    fixed_substeps: int = 1
    chunk_steps: int = 50
    max_chunk_steps: int = 2000
    stiff: bool = False
    event_time_tol_s: float = 1e-9
    uav_flight_time_s: float = 2.0
    max_attached_time_s: float = 30.0
    max_cart_time_s: float = 30.0
    jit: bool = False
    compiled: bool | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "integrator", coerce(IntegratorKind, self.integrator, field="integrator",
                                                      error=InputRejected))
        positive = ("rtol", "atol", "output_step_s", "event_time_tol_s", "uav_flight_time_s",
                    "max_attached_time_s", "max_cart_time_s")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in positive and not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InputRejected(f"{f.name} = {value!r}: expected a finite number > 0", field=f.name)
            if f.name in ("fixed_substeps", "chunk_steps", "max_chunk_steps") and not (
                    isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise InputRejected(f"{f.name} = {value!r}: expected an integer >= 1", field=f.name)
        if self.max_chunk_steps < self.chunk_steps:
            raise InputRejected(f"max_chunk_steps = {self.max_chunk_steps!r}: expected at least chunk_steps = "
                                f"{self.chunk_steps!r}", field="max_chunk_steps")
        if self.event_time_tol_s >= self.output_step_s:
            raise InputRejected(f"event_time_tol_s = {self.event_time_tol_s!r}: expected a value below "
                                f"output_step_s = {self.output_step_s!r} s", field="event_time_tol_s")
