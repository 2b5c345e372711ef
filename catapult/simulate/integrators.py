"""Time-scaled CasADi integrators: one integrator object for any step length and start time.

A phase integrates ``dx/dt = f(t, x, launch_vector)``. With ``t = t0 + s tau`` the integrator solves

    dx/ds = tau f(t0 + s tau, x, launch_vector),   s in [0, 1],

with ``t0`` and ``tau`` among its parameters, so the same object integrates a step of any length from any
time: the output grid (``n`` steps of ``dt`` in one call, outputs at ``s = k / n``) and the re-integration
over a fraction of a step that event location needs (:mod:`catapult.simulate.events`).

A call of ``n`` output steps needs an integrator of its own (the output times are fixed when it is built):
one is built, on first use, for every multiple of ``chunk_steps`` up to ``max_chunk_steps`` that the runs ask
for. Every call restarts the solver (CVODES from order 1 with a small step), so the engine asks for calls as
long as its events allow.

Compiled by default: the time-scaled right-hand side (with its Jacobian, for the Newton iterations of
BDF, IDAS and collocation), the event monitor and any companion Functions of the segment are generated as
C, built once into the compiled-function cache (:mod:`catapult.runtime.compiled`) and loaded with
:func:`casadi.external`; the integrators are then built on an MX right-hand side that calls the compiled
code. Without a compiler, or with ``compiled=False``, the same integrators run on CasADi's virtual machine.
"""

from __future__ import annotations

import re
import threading
from dataclasses import dataclass

import casadi as ca
import numpy as np

from catapult.runtime.compiled import compilation_enabled, compile_functions
from catapult.simulate.options import IntegratorKind, SimulationOptions

__all__ = ["JIT_OPTIONS", "BlockCall", "IntegratorFailure", "IntegratorSettings", "PointCall",
           "TimeScaledIntegrator"]

#: CasADi options that compile a Function to C with the system compiler (``SimulationOptions.jit``).
JIT_OPTIONS: dict = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"], "verbose": False}}


class IntegratorFailure(RuntimeError):
    """A CasADi integrator call failed; ``status`` is the solver's return flag when it gave one."""

    def __init__(self, message: str, status: str | None) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class IntegratorSettings:
    """The parts of :class:`~catapult.simulate.options.SimulationOptions` that shape an integrator.

    Attributes
    ----------
    kind : IntegratorKind
        The CasADi integrator plugin.
    rtol, atol : float
        Tolerances of the adaptive integrators.
    chunk_steps : int
        Output steps of the shortest integrator call; every call integrates a multiple of it, or
        ``max_chunk_steps``.
    max_chunk_steps : int
        Most output steps of one integrator call.
    fixed_substeps : int
        Steps per output step of the fixed-step integrators.
    stiff : bool
        BDF with Newton iterations for CVODES.
    jit : bool
        Compile the integrator's functions just in time.
    compiled : bool
        Run the segment's functions compiled through the compiled-function cache (:mod:`catapult.runtime.compiled`).
    """

    kind: IntegratorKind
    rtol: float
    atol: float
    chunk_steps: int
    max_chunk_steps: int
    fixed_substeps: int
    stiff: bool
    jit: bool
    compiled: bool = False

    @classmethod
    def from_options(cls, options: SimulationOptions) -> IntegratorSettings:
        """The settings of ``options``.

        Parameters
        ----------
        options : SimulationOptions
            The simulation's numerical settings.
        """
        compiled = compilation_enabled(options.compiled) and not options.jit
        return cls(options.integrator, options.rtol, options.atol, options.chunk_steps,
                   options.max_chunk_steps, options.fixed_substeps, options.stiff, options.jit, compiled)


_STATUS = re.compile(r'returned "([A-Z_]+)"')
_SOURCE = re.compile(r"^\S*\.(?:cpp|hpp):\d+:\s*")


def _plugin_options(settings: IntegratorSettings, steps: int) -> dict:
    opts: dict = {"show_eval_warnings": False}
    if settings.kind.adaptive:
        opts.update(abstol=settings.atol, reltol=settings.rtol, max_num_steps=100_000,
                    disable_internal_warnings=True)
        if settings.kind is IntegratorKind.CVODES and not settings.stiff:
            opts.update(linear_multistep_method="adams", nonlinear_solver_iteration="functional")
    else:
        opts.update(number_of_finite_elements=steps * settings.fixed_substeps, simplify=True)
    if settings.jit:
        opts.update(JIT_OPTIONS)
    return opts


class TimeScaledIntegrator:
    """Integrator of ``dx/dt = f(t, x, launch_vector)`` over steps of any length (see the module docstring).

    Parameters
    ----------
    name : str
        Name of the CasADi integrators.
    t, x, launch_vector : casadi.SX
        Symbols of time [s], state (12) and launch vector.
    rhs : casadi.SX
        ``f(t, x, launch_vector)``.
    monitor : casadi.Function
        ``(t, x, launch_vector) -> m``, evaluated at every output step inside the same call as the integration.
    settings : IntegratorSettings
        Plugin, tolerances, grid size, whether to compile.
    companions : sequence of casadi.Function
        Other Functions of the segment, compiled into the same library (see :attr:`companions`).
    compile : bool
        False keeps this integrator on the virtual machine even when ``settings.compiled`` is set.

    Attributes
    ----------
    monitor : casadi.Function
        ``monitor``, compiled when the integrator is.
    companions : tuple of casadi.Function
        ``companions``, compiled when the integrator is, in the given order.
    compiled : bool
        Whether the integrator runs compiled code.
    granule, max_steps : int
        ``settings.chunk_steps`` and ``settings.max_chunk_steps``: a call integrates a multiple of
        ``granule`` output steps, at most ``max_steps``.
    """

    def __init__(self, name: str, t: ca.SX, x: ca.SX, launch_vector: ca.SX, rhs: ca.SX, monitor: ca.Function,
                 settings: IntegratorSettings, *, companions: tuple[ca.Function, ...] = (),
                 compile: bool = True) -> None:
        s, t0, tau = ca.SX.sym("s"), ca.SX.sym("t0"), ca.SX.sym("tau")
        ode = tau * ca.substitute(rhs, t, t0 + s * tau)
        params = ca.vertcat(t0, tau, launch_vector)
        dae: dict | ca.Function = {"t": s, "x": x, "p": params, "ode": ode}
        self.monitor, self.companions, self.compiled = monitor, tuple(companions), False
        self._block: ca.Function | None = None
        if settings.compiled and compile:
            # Named as CasADi's DAE inputs and outputs, so that the integrator takes the loaded Function itself
            # (no MX wrapper between the solver and the compiled code).
            none = ca.SX(0, 1)
            ode_fun = ca.Function(f"{name}_ode", [s, x, ca.SX.sym("z", 0), params, ca.SX.sym("u", 0)],
                                  [ode, none, none, none], ca.dyn_in(), ca.dyn_out())
            # The Jacobian is compiled only where the integrator iterates Newton on it: CVODES-Adams uses
            # functional iteration and the explicit rk none, and the Jacobian is most of the compile time
            # (7 s of 8 s for the attached pair at -O2). CVODES builds one at set-up all the same; there it
            # is a finite difference that is never evaluated.
            newton = settings.stiff or settings.kind in (IntegratorKind.IDAS, IntegratorKind.COLLOCATION)
            # The monitor over a granule of output steps, a loop in the library: a call of the compiled
            # monitor costs about 0.2 us more than its own work, which mapped over every output step was as
            # much as the UAV's whole monitor.
            block = monitor.map(f"{name}_monitor_block", "serial", settings.chunk_steps, [2], [])
            built = compile_functions([ode_fun, monitor, block, *companions],
                                      derivatives=[ode_fun.name()] if newton else [], label=f"the {name} segment",
                                      external_options={"enable_fd": not newton})
            if built[0].class_name() == "External":
                dae = built[0]
                self.monitor, self._block, self.compiled = built[1], built[2], True
                self.companions = tuple(built[3:])
        self.settings, self.name, self._dae = settings, name, dae
        self.granule, self.max_steps = settings.chunk_steps, max(settings.max_chunk_steps, settings.chunk_steps)
        self._symbols = (ca.MX.sym("t0"), ca.MX.sym("tau"), ca.MX.sym("x0", x.numel()),
                         ca.MX.sym("launch_vector", launch_vector.numel()))
        self._chunks: dict[int, _Buffered] = {}
        t0_, tau_, x0_, q_ = self._symbols
        single = ca.integrator(f"{name}_step", settings.kind.value, dae, 0.0, 1.0, _plugin_options(settings, 1))
        self._single = _Buffered(
            ca.Function(f"{name}_single", [t0_, tau_, x0_, q_], [single(x0=x0_, p=ca.vertcat(t0_, tau_, q_))["xf"]])
        )

    def call_steps(self, n: int) -> int:
        """Output steps of the call that integrates at least ``n`` (``1 <= n <= max_steps``): the next
        multiple of :attr:`granule`, at most :attr:`max_steps`.

        Parameters
        ----------
        n : int
            Output steps wanted.
        """
        return min(-(-n // self.granule) * self.granule, self.max_steps)

    def _chunk(self, m: int) -> _Buffered:
        """The call of ``m`` output steps: integrate, and evaluate the monitor at every output step."""
        if (chunk := self._chunks.get(m)) is None:
            t0_, tau_, x0_, q_ = self._symbols
            fractions = [k / m for k in range(1, m + 1)]
            grid = ca.integrator(
                f"{self.name}_grid{m}",
                self.settings.kind.value,
                self._dae,
                0.0,
                fractions,
                _plugin_options(self.settings, m),
            )
            states = grid(x0=x0_, p=ca.vertcat(t0_, tau_, q_))["xf"]
            times = t0_ + tau_ * ca.DM(fractions).T
            if self._block is not None and m % self.granule == 0:
                values = self._block.map(m // self.granule)(times, states, q_)
            else:
                values = self.monitor.map(m)(times, states, q_)
            chunk = self._chunks[m] = _Buffered(
                ca.Function(f"{self.name}_chunk{m}", [t0_, tau_, x0_, q_], [states, values])
            )
        return chunk

    def bare(self, m: int) -> ca.Function:
        """The plain CasADi integrator of ``m`` output steps, ``s = k / m``, without the monitor: the same
        right-hand side (compiled when this integrator is) and plugin options as the engine's calls, for
        comparisons (``benchmarks/bench_simulate.py``). Call it with ``x0`` and ``p = [t0, tau, launch_vector]``.

        Parameters
        ----------
        m : int
            Output steps, >= 1 (1: the end of the step only).
        """
        return ca.integrator(
            f"{self.name}_bare{m}",
            self.settings.kind.value,
            self._dae,
            0.0,
            [k / m for k in range(1, m + 1)],
            _plugin_options(self.settings, m),
        )

    @staticmethod
    def _failure(exc: RuntimeError) -> IntegratorFailure:
        text = str(exc)
        match = _STATUS.search(text)
        lines = [ln for ln in text.splitlines() if ln.strip()]
        last = _SOURCE.sub("", lines[-1]) if lines else text
        return IntegratorFailure(last, match.group(1) if match else None)

    def grid(
        self, t0: float, x0: np.ndarray, launch_vector: np.ndarray, dt: float, n: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """States and monitor values after ``1 .. m`` steps of ``dt`` [s] from ``x0`` at ``t0``, where
        ``m = call_steps(n) >= n``.

        Returns arrays of shapes ``(m, 12)`` and ``(m, n_monitor)``; ``launch_vector`` is the launch vector.

        Parameters
        ----------
        t0 : float
            Start time [s].
        x0 : numpy.ndarray
            State at ``t0``.
        launch_vector : numpy.ndarray
            The launch vector.
        dt : float
            Step [s].
        n : int
            Output steps wanted, ``1 <= n <= max_steps``.
        """
        m = self.call_steps(n)
        try:
            states, values = self._chunk(m)(t0, m * dt, x0, launch_vector)
        except RuntimeError as exc:
            raise self._failure(exc) from None
        return states, values

    def step(self, t0: float, x0: np.ndarray, launch_vector: np.ndarray, tau: float) -> np.ndarray:
        """State after one step of ``tau`` [s] from ``x0`` at ``t0``, shape ``(12,)``.

        Parameters
        ----------
        t0 : float
            Start time [s].
        x0 : numpy.ndarray
            State at ``t0``.
        launch_vector : numpy.ndarray
            The launch vector.
        tau : float
            Step [s].
        """
        try:
            (state,) = self._single(t0, tau, x0, launch_vector)
        except RuntimeError as exc:
            raise self._failure(exc) from None
        return state.ravel()


class _Buffered:
    """A CasADi Function called through its buffer interface: NumPy arrays in and out without conversion.

    The Function takes ``(t0, tau, x0, launch_vector)``; the outputs come back as fresh arrays in C order, each of the
    transposed shape of the CasADi output (``12 x n`` becomes ``(n, 12)``). Not thread-safe (one buffer).
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self._buffer, self._eval = fun.buffer()
        self._args = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
        self._results = [np.zeros((fun.size2_out(i), fun.size1_out(i))) for i in range(fun.n_out())]
        for i, arr in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(self._results):
            self._buffer.set_res(i, memoryview(arr))

    def __call__(self, t0: float, tau: float, x0: np.ndarray, launch_vector: np.ndarray) -> list[np.ndarray]:
        self._args[0][0], self._args[1][0] = t0, tau
        self._args[2][:] = x0
        self._args[3][:] = launch_vector
        self._eval()
        return [arr.copy() for arr in self._results]


class PointCall:
    """``fun(t, x, launch_vector)`` at one point through the buffer interface, the launch vector ``launch_vector`` kept.

    ``fun`` takes a time [s], a state (12) and the launch vector and returns one column. The launch vector
    is copied into the buffer only when a different object is passed (a segment run passes the same one
    every time), so a call costs the evaluation and two small copies. One buffer, behind a lock.

    Parameters
    ----------
    fun : casadi.Function
        ``(t, x, launch_vector) -> column``, dense.
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self._buffer, self._eval = fun.buffer()
        self._t, self._x, self._q = np.zeros(1), np.zeros(fun.nnz_in(1)), np.zeros(fun.nnz_in(2))
        self._out = np.zeros(fun.nnz_out(0))
        for i, arr in enumerate((self._t, self._x, self._q)):
            self._buffer.set_arg(i, memoryview(arr))
        self._buffer.set_res(0, memoryview(self._out))
        self._q_of: object = None
        self._lock = threading.Lock()

    def __call__(self, t: float, x: np.ndarray, launch_vector: object) -> np.ndarray:
        with self._lock:
            if launch_vector is not self._q_of:
                self._q[:] = np.asarray(launch_vector, dtype=float).ravel()
                self._q_of = launch_vector
            self._t[0] = t
            self._x[:] = x
            self._eval()
            return self._out.copy()


class BlockCall:
    """``fun(t, x, launch_vector)`` at any number of points through a block Function and the buffer interface.

    The block evaluates ``fun`` at a fixed number of points in one call (``fun.map(size, "serial")`` with
    ``launch_vector`` shared, compiled into the segment's library with the rest): the points go through it ``size`` at a
    time, the last block padded with its first point. A mapped call per table through CasADi's ``DM`` inputs
    cost about 1.5 us per point, the compiled block through its buffers 0.2 us. One buffer, so a lock: the
    tables of results that share a segment model may be asked for from several threads at once.

    Parameters
    ----------
    block : casadi.Function
        ``(t[1 x size], x[n_x x size], launch_vector) -> values[n_out x size]``, dense.
    """

    def __init__(self, block: ca.Function) -> None:
        self.block = block
        self.size = block.size2_in(0)
        self._buffer, self._eval = block.buffer()
        self._t, self._x = np.zeros(self.size), np.zeros((self.size, block.size1_in(1)))
        self._q = np.zeros(block.nnz_in(2))
        self._out = np.zeros((self.size, block.size1_out(0)))
        for i, arr in enumerate((self._t, self._x, self._q)):
            self._buffer.set_arg(i, memoryview(arr))
        self._buffer.set_res(0, memoryview(self._out))
        self._lock = threading.Lock()

    def __call__(self, times: np.ndarray, states: np.ndarray, launch_vector: np.ndarray | ca.DM) -> np.ndarray:
        """Values at every point, shape ``(len(times), n_out)``.

        Parameters
        ----------
        times : numpy.ndarray
            Times [s], shape ``(n,)``.
        states : numpy.ndarray
            States, shape ``(n, n_x)``.
        launch_vector : numpy.ndarray or casadi.DM
            The launch vector.
        """
        times, states = np.asarray(times, dtype=float).ravel(), np.asarray(states, dtype=float)
        result = np.empty((len(times), self._out.shape[1]))
        with self._lock:
            self._q[:] = np.asarray(launch_vector, dtype=float).ravel()
            for start in range(0, len(times), self.size):
                count = min(self.size, len(times) - start)
                self._t[:count], self._x[:count] = times[start : start + count], states[start : start + count]
                if count < self.size:
                    self._t[count:], self._x[count:] = self._t[0], self._x[0]
                self._eval()
                result[start : start + count] = self._out[:count]
        return result
