"""Time-scaled CasADi integrators: one integrator object for any step length and start time.

A phase integrates ``dx/dt = f(t, x, q)``. With ``t = t0 + s tau`` the integrator solves

    dx/ds = tau f(t0 + s tau, x, q),   s in [0, 1],

with ``t0`` and ``tau`` among its parameters, so the same object integrates a step of any length from any
time: the output grid (``n`` steps of ``dt`` in one call, outputs at ``s = k / n``) and the re-integration
over a fraction of a step that event location needs (:mod:`catapult.simulate.events`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .options import IntegratorKind, SimulationOptions

__all__ = ["JIT_OPTIONS", "IntegratorFailure", "IntegratorSettings", "TimeScaledIntegrator"]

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
        Output steps per integrator call.
    fixed_substeps : int
        Steps per output step of the fixed-step integrators.
    stiff : bool
        BDF with Newton iterations for CVODES.
    jit : bool
        Compile the integrator's functions just in time.
    """

    kind: IntegratorKind
    rtol: float
    atol: float
    chunk_steps: int
    fixed_substeps: int
    stiff: bool
    jit: bool

    @classmethod
    def from_options(cls, options: SimulationOptions) -> IntegratorSettings:
        """The settings of ``options``.

        Parameters
        ----------
        options : SimulationOptions
            The simulation's numerical settings.
        """
        return cls(options.integrator, options.rtol, options.atol, options.chunk_steps,
                   options.fixed_substeps, options.stiff, options.jit)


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
    """Integrator of ``dx/dt = f(t, x, q)`` over steps of any length (see the module docstring).

    Parameters
    ----------
    name : str
        Name of the CasADi integrators.
    t, x, q : casadi.SX
        Symbols of time [s], state (12) and launch vector.
    rhs : casadi.SX
        ``f(t, x, q)``.
    monitor : casadi.Function
        ``(t, x, q) -> m``, evaluated at every output step inside the same call as the integration.
    settings : IntegratorSettings
        Plugin, tolerances, grid size.
    """

    def __init__(self, name: str, t: ca.SX, x: ca.SX, q: ca.SX, rhs: ca.SX, monitor: ca.Function,
                 settings: IntegratorSettings) -> None:
        s, t0, tau = ca.SX.sym("s"), ca.SX.sym("t0"), ca.SX.sym("tau")
        ode = tau * ca.substitute(rhs, t, t0 + s * tau)
        dae = {"t": s, "x": x, "p": ca.vertcat(t0, tau, q), "ode": ode}
        n = settings.chunk_steps
        self.settings = settings
        self.steps = n
        fractions = [k / n for k in range(1, n + 1)]
        grid = ca.integrator(f"{name}_grid", settings.kind.value, dae, 0.0, fractions, _plugin_options(settings, n))
        single = ca.integrator(f"{name}_step", settings.kind.value, dae, 0.0, 1.0, _plugin_options(settings, 1))
        t0_, tau_, x0_, q_ = ca.MX.sym("t0"), ca.MX.sym("tau"), ca.MX.sym("x0", x.numel()), ca.MX.sym("q", q.numel())
        # One call integrates a chunk and evaluates the monitor at its output steps.
        states = grid(x0=x0_, p=ca.vertcat(t0_, tau_, q_))["xf"]
        values = monitor.map(n)(t0_ + tau_ * ca.DM(fractions).T, states, q_)
        self._chunk = _Buffered(ca.Function(f"{name}_chunk", [t0_, tau_, x0_, q_], [states, values]))
        self._single = _Buffered(ca.Function(f"{name}_single", [t0_, tau_, x0_, q_],
                                             [single(x0=x0_, p=ca.vertcat(t0_, tau_, q_))["xf"]]))

    @staticmethod
    def _failure(exc: RuntimeError) -> IntegratorFailure:
        text = str(exc)
        match = _STATUS.search(text)
        lines = [ln for ln in text.splitlines() if ln.strip()]
        last = _SOURCE.sub("", lines[-1]) if lines else text
        return IntegratorFailure(last, match.group(1) if match else None)

    def grid(self, t0: float, x0: np.ndarray, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """States and monitor values after ``1 .. steps`` steps of ``dt`` [s] from ``x0`` at ``t0``.

        Returns arrays of shapes ``(steps, 12)`` and ``(steps, n_monitor)``; ``q`` is the launch vector.

        Parameters
        ----------
        t0 : float
            Start time [s].
        x0 : numpy.ndarray
            State at ``t0``.
        q : numpy.ndarray
            The launch vector.
        dt : float
            Step [s].
        """
        try:
            states, values = self._chunk(t0, self.steps * dt, x0, q)
        except RuntimeError as exc:
            raise self._failure(exc) from None
        return states, values

    def step(self, t0: float, x0: np.ndarray, q: np.ndarray, tau: float) -> np.ndarray:
        """State after one step of ``tau`` [s] from ``x0`` at ``t0``, shape ``(12,)``.

        Parameters
        ----------
        t0 : float
            Start time [s].
        x0 : numpy.ndarray
            State at ``t0``.
        q : numpy.ndarray
            The launch vector.
        tau : float
            Step [s].
        """
        try:
            (state,) = self._single(t0, tau, x0, q)
        except RuntimeError as exc:
            raise self._failure(exc) from None
        return state.ravel()


class _Buffered:
    """A CasADi Function called through its buffer interface: NumPy arrays in and out without conversion.

    The Function takes ``(t0, tau, x0, q)``; the outputs come back as fresh arrays in C order, each of the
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

    def __call__(self, t0: float, tau: float, x0: np.ndarray, q: np.ndarray) -> list[np.ndarray]:
        self._args[0][0], self._args[1][0] = t0, tau
        self._args[2][:] = x0
        self._args[3][:] = q
        self._eval()
        return [arr.copy() for arr in self._results]
