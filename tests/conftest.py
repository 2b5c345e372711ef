"""Session-wide test settings.

The compiled-function cache (:mod:`catapult.runtime.compiled`) points at a temporary folder for the whole session
(also inherited by the CLI subprocesses the tests start and by pytest-xdist's workers), so the suite never
reads or writes the user's cache, and each model library is compiled at most once per run. Builds use
``-O1``: the flags are part of the cache key, and ``-O1`` compiles the model in about half the time of the
default ``-O2``. The optimiser's stage functions run on CasADi's virtual machine here
(``CATAPULT_COMPILE_NLP=0``): their first builds take 5-60 s per kind of stage, more than the default suite's
budget; the slow cases that check the compiled optimiser ask for it with ``Solver(compiled=True)``.
"""

from __future__ import annotations

import os
import shutil
import tempfile

# One folder for the whole run: pytest-xdist's workers inherit it from the controlling process (the cache is
# safe for concurrent builders), so each library is compiled once per run, not once per worker. Only the
# process that made the folder removes it, after its workers have finished.
_OWNER = "CATAPULT_TEST_CACHE" not in os.environ
_CACHE = tempfile.mkdtemp(prefix="catapult-test-cache-") if _OWNER else os.environ["CATAPULT_TEST_CACHE"]
os.environ["CATAPULT_TEST_CACHE"] = _CACHE
os.environ["CATAPULT_CACHE_DIR"] = _CACHE
os.environ.setdefault("CATAPULT_CFLAGS", "-O1")
os.environ.pop("CATAPULT_COMPILE", None)
os.environ["CATAPULT_COMPILE_NLP"] = "0"


def pytest_sessionfinish(session, exitstatus) -> None:  # the hook's signature
    if _OWNER:
        shutil.rmtree(_CACHE, ignore_errors=True)
