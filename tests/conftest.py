"""Session-wide test settings.

The compiled-function cache (:mod:`catapult.compiled`) points at a temporary folder for the whole session
(also inherited by the CLI subprocesses the tests start), so the suite never reads or writes the user's
cache, and each model library is compiled at most once per session. Builds use ``-O1``: the flags are part
of the cache key, and ``-O1`` compiles the model in about half the time of the default ``-O2``.
"""

from __future__ import annotations

import os
import shutil
import tempfile

_CACHE = tempfile.mkdtemp(prefix="catapult-test-cache-")
os.environ["CATAPULT_CACHE_DIR"] = _CACHE
os.environ.setdefault("CATAPULT_CFLAGS", "-O1")
os.environ.pop("CATAPULT_COMPILE", None)


def pytest_sessionfinish(session, exitstatus) -> None:  # the hook's signature
    shutil.rmtree(_CACHE, ignore_errors=True)
