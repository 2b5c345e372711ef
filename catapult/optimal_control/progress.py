"""Progress of a running solve: IPOPT's iterations reported while it works (``catapult optimize`` on stderr).

:class:`IterationMonitor` is a :class:`casadi.Callback` that IPOPT calls after every iteration (the
``iteration_callback`` option of :func:`casadi.nlpsol`, set by :meth:`~.solver.Solver.plugin_options`). It
does nothing unless a sink is installed for the current thread of work with :func:`reporting_iterations`, so
library calls stay silent and the solver instance built once per shape serves both. Reports are throttled to
one per :data:`REPORT_INTERVAL_S` (the solver's own final status line follows the solve).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import casadi as ca

__all__ = ["REPORT_INTERVAL_S", "reporting_iterations"]  # IterationMonitor: for Solver only

#: Least time between two progress lines of one solve [s].
REPORT_INTERVAL_S = 1.0

_SINK: list[Callable[[str], None]] = []
#: Every monitor built in this process: CasADi holds only a reference, so the callback must outlive its solver.
_LIVE: list[IterationMonitor] = []


@contextmanager
def reporting_iterations(sink: Callable[[str], None]) -> Iterator[None]:
    """Report the iterations of the solves inside the block to ``sink`` (one line at a time), counted from
    the start of the block.

    Parameters
    ----------
    sink : callable
        Called with a line such as ``"IPOPT iteration 12: objective 14.0631"``.
    """
    for monitor in _LIVE:
        monitor.restart()
    _SINK.append(sink)
    try:
        yield
    finally:
        _SINK.pop()


class IterationMonitor(ca.Callback):
    """The ``iteration_callback`` of an NLP solver with ``n_x`` variables and ``n_g`` constraints.

    Parameters
    ----------
    n_x, n_g, n_p : int
        Sizes of the decision vector, the constraints and the parameters of the NLP.
    """

    def __init__(self, n_x: int, n_g: int, n_p: int) -> None:
        ca.Callback.__init__(self)
        self._sizes = {"x": n_x, "lam_x": n_x, "g": n_g, "lam_g": n_g, "lam_p": n_p, "f": 1}
        self._iteration, self._last = 0, -float("inf")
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
        if _SINK:
            now = time.perf_counter()
            self._iteration += 1
            if now - self._last >= REPORT_INTERVAL_S:
                self._last = now
                _SINK[-1](f"IPOPT iteration {self._iteration}: objective {float(arg[ca.nlpsol_out().index('f')]):.6g}")
        return [0]

    def restart(self) -> None:
        """Count the iterations of a new solve from zero."""
        self._iteration, self._last = 0, -float("inf")
