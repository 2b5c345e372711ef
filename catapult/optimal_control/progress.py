"""Progress of a running solve: the solver's iterations reported while it works (``catapult optimize`` on stderr).

:class:`IterationMonitor` is a :class:`casadi.Callback` that IPOPT and the SQP (``sqpmethod``) call after every
iteration (the ``iteration_callback`` option of :func:`casadi.nlpsol`, set by
:meth:`~.solver.Solver.plugin_options`). It
does nothing unless a sink is installed for the current thread of work with :func:`reporting_iterations`, so
library calls stay silent and the solver instance built once per shape serves both. Reports are throttled to
one per :data:`REPORT_INTERVAL_S` (the solver's own final status line follows the solve). The same callback
enforces an :func:`iteration_budget` (a sweep's bound on a point the solver cannot reach): past it, it asks
the solver to stop. fatrop's interface takes no callback.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import casadi as ca
import numpy as np

from catapult.optimal_control.errors import ProblemError

# (IterationMonitor is for catapult.optimal_control.solver, not exported)
__all__ = ["REPORT_INTERVAL_S", "USER_STOP", "iteration_budget", "multipliers_diverged", "reporting_iterations"]

#: Least time between two progress lines of one solve [s].
REPORT_INTERVAL_S = 1.0

#: The return status of IPOPT and of the SQP when the iteration callback stops them (here: an
#: :func:`iteration_budget` spent).
USER_STOP = "User_Requested_Stop"

_SINK: list[Callable[[str], None]] = []
_BUDGET: list[tuple[int, float]] = []  # (iterations, largest multiplier) of each iteration_budget
#: Every monitor built in this process: CasADi holds only a reference, so the callback must outlive its solver.
_LIVE: list[IterationMonitor] = []


@contextmanager
def reporting_iterations(sink: Callable[[str], None]) -> Iterator[None]:
    """Report the iterations of the solves inside the block to ``sink`` (one line at a time), counted from
    the start of the block.

    Parameters
    ----------
    sink : callable
        Called with a line such as ``"IPOPT iteration 12: objective 14.0631"`` (``"SQP iteration 3: ..."``).
    """
    for monitor in _LIVE:
        monitor.restart()
    _SINK.append(sink)
    try:
        yield
    finally:
        _SINK.pop()


@contextmanager
def iteration_budget(iterations: int, *, max_multiplier: float = math.inf) -> Iterator[None]:
    """Stop the IPOPT and SQP solves inside the block after ``iterations`` iterations, counted from the start of
    the block, or at the first iterate with a multiplier larger than ``max_multiplier`` in magnitude (the solver
    then returns :data:`USER_STOP`); fatrop has no iteration callback and is not stopped.

    Parameters
    ----------
    iterations : int
        Iterations allowed, >= 1 (a bound below the solver's own ``max_iterations``, which still applies).
    max_multiplier : float
        Largest magnitude of a constraint or bound multiplier (of the scaled NLP) an iterate may have (a sweep's
        sign of diverged multipliers, :data:`~.sweep.DIVERGED_MULTIPLIER`); no limit by default.
    """
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
        raise ProblemError(f"iteration_budget = {iterations!r}: expected an integer >= 1", field="iteration_budget")
    if not max_multiplier > 0:
        raise ProblemError(f"max_multiplier = {max_multiplier!r}: expected a number > 0", field="max_multiplier")
    for monitor in _LIVE:
        monitor.restart_budget()
    _BUDGET.append((iterations, float(max_multiplier)))
    try:
        yield
    finally:
        _BUDGET.pop()


def multipliers_diverged(lam_g: object, lam_x: object, largest: float) -> bool:
    """Whether a multiplier of ``lam_g`` or ``lam_x`` is beyond ``largest`` in magnitude, or not finite.

    Parameters
    ----------
    lam_g, lam_x : array_like
        The row and bound multipliers of an iterate.
    largest : float
        The largest magnitude accepted.
    """
    values = np.concatenate([np.asarray(lam_g, dtype=float).ravel(), np.asarray(lam_x, dtype=float).ravel()])
    return bool(values.size) and not np.max(np.abs(values)) <= largest


class IterationMonitor(ca.Callback):
    """The ``iteration_callback`` of an NLP solver with ``n_x`` variables and ``n_g`` constraints.

    Parameters
    ----------
    n_x, n_g, n_p : int
        Sizes of the decision vector, the constraints and the parameters of the NLP.
    solver : str
        The solver's name in the progress lines.
    """

    def __init__(self, n_x: int, n_g: int, n_p: int, solver: str = "IPOPT") -> None:
        ca.Callback.__init__(self)
        self.solver = solver
        self._sizes = {"x": n_x, "lam_x": n_x, "g": n_g, "lam_g": n_g, "lam_p": n_p, "f": 1}
        self._iteration, self._last = 0, -float("inf")
        self._spent = 0
        self.construct("iteration_monitor", {})
        _LIVE.append(self)

    # -- the casadi.Callback protocol: inputs are the nlpsol outputs, one dummy output

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._sizes.get(ca.nlpsol_out(i), 0), 1)

    def eval(self, arg: list) -> list:
        # IPOPT and sqpmethod call back after every iteration and once before the first: iteration k is call k + 1.
        self._spent += 1
        if _BUDGET:
            iterations, largest = _BUDGET[-1]
            if self._spent > iterations or (largest < math.inf and self._diverged(arg, largest)):
                return [1]  # non-zero: the solver stops with User_Requested_Stop
        if _SINK:
            now = time.perf_counter()
            iteration, self._iteration = self._iteration, self._iteration + 1  # the first call is iteration 0
            if now - self._last >= REPORT_INTERVAL_S:
                self._last = now
                objective = float(arg[ca.nlpsol_out().index("f")])
                _SINK[-1](f"{self.solver} iteration {iteration}: objective {objective:.6g}")
        return [0]

    @staticmethod
    def _diverged(arg: list, largest: float) -> bool:
        """Whether the iterate's multipliers reach beyond ``largest`` (:func:`multipliers_diverged`)."""
        names = ca.nlpsol_out()
        return multipliers_diverged(arg[names.index("lam_g")], arg[names.index("lam_x")], largest)

    def restart(self) -> None:
        """Count the iterations of a new solve from zero."""
        self._iteration, self._last = 0, -float("inf")

    def restart_budget(self) -> None:
        """Count the iterations against a new :func:`iteration_budget` from zero."""
        self._spent = 0
