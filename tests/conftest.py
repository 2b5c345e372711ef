"""Session-wide test settings.

The compiled-function cache (:mod:`catapult.runtime.compiled`) points at the suite's own folder,
``$XDG_CACHE_HOME/catapult-tests/compiled`` (``~/.cache`` by default; ``CATAPULT_TEST_CACHE`` names another), for
the whole session (also inherited by the CLI subprocesses the tests start and by pytest-xdist's workers): the
suite never reads or writes the user's cache, each library is compiled at most once per run, and a later run on
the same machine finds it there (the entries are keyed by the expressions, the compiler, its flags and CasADi's
version, and verified by their SHA-256 when loaded). The cases that test compiling itself use folders of their
own, fresh for each case. Builds use
``-O1``: the flags are part of the cache key, and ``-O1`` compiles the model in about half the time of the
default ``-O2``. The optimiser's stage functions run on CasADi's virtual machine here
(``CATAPULT_COMPILE_NLP=0``): their first builds take 5-60 s per kind of stage, more than the default suite's
budget; the slow cases that check the compiled optimiser ask for it with ``Solver(compiled=True)``.
"""

from __future__ import annotations

import os

# One folder for every run: pytest-xdist's workers inherit it from the controlling process (the cache is safe
# for concurrent builders), so each library is compiled once, not once per worker or per run.
_CACHE = os.environ.get("CATAPULT_TEST_CACHE") or os.path.join(
    os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "catapult-tests", "compiled")
os.makedirs(_CACHE, exist_ok=True)
os.environ["CATAPULT_TEST_CACHE"] = _CACHE
os.environ["CATAPULT_CACHE_DIR"] = _CACHE
os.environ.setdefault("CATAPULT_CFLAGS", "-O1")
os.environ.pop("CATAPULT_COMPILE", None)
os.environ["CATAPULT_COMPILE_NLP"] = "0"
os.environ.setdefault("CATAPULT_OPTIMISED_BUILD", "never")  # quick builds only: nothing left running in the background



# -- the SQP's real-time steps (tests/test_optimal_control_update.py, tests/test_optimal_control_realtime.py): one
# optimizer and its cold optimum per module, RK4 multiple shooting at N = 20 on the virtual machine

import pytest  # noqa: E402


@pytest.fixture(scope="module")
def sqp():
    """An SQP optimizer of the default problem, ``MultipleShooting(N=20)``."""
    from catapult.optimal_control import LaunchOptimizer, LaunchProblem, MultipleShooting, Solver

    return LaunchOptimizer(LaunchProblem(), MultipleShooting(N=20), Solver(choice="sqp"))


@pytest.fixture(scope="module")
def optimum(sqp):
    """The cold optimum of :func:`sqp`."""
    return sqp.solve()
