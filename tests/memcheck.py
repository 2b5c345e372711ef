"""Memory checks of the generated C example, shared by ``test_codegen_c.py`` and ``test_generated_c.py``.

The check every machine runs needs only gcc (the README's requirement): the example is built with
AddressSanitizer and UndefinedBehaviorSanitizer (``-fsanitize=address,undefined``, LeakSanitizer included)
and any finding aborts it with a non-zero exit. Valgrind's memcheck runs in addition where it is installed;
where it is not, that extra check is skipped with the reason shown (``-ra``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

#: gcc flags of the sanitised build: strict C99 as the Makefile, every finding fatal, frames kept for reports.
SANITIZE_FLAGS = ("-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Wmissing-prototypes", "-Werror", "-pedantic",
                  "-fno-omit-frame-pointer", "-fsanitize=address,undefined", "-fno-sanitize-recover=all")
#: Runtime options: leaks reported, the first error ends the run with exit 1 (not the sanitizers' default 0).
SANITIZE_ENV = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:exitcode=1:abort_on_error=0",
                "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=1"}
TIMEOUT_S = 300.0


def build_sanitized(c_dir: Path, dest: Path) -> Path:
    """Copy the C folder ``c_dir`` to ``dest`` and build it with its own Makefile under the sanitizers.

    Returns
    -------
    pathlib.Path
        The sanitised ``catapult_example``.
    """
    shutil.copytree(c_dir, dest)
    flags = " ".join(SANITIZE_FLAGS)
    done = subprocess.run(["make", "-C", str(dest), f"CFLAGS={flags}", "LDFLAGS=-fsanitize=address,undefined"],
                          capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
    assert done.returncode == 0, f"sanitised build failed:\n{done.stderr[-4000:]}"
    return dest / "catapult_example"


def run_sanitized(example: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Run a sanitised example; fail with the sanitizer's report on any finding (or any other stderr)."""
    done = subprocess.run([str(example), *args], capture_output=True, text=True, timeout=TIMEOUT_S, check=False,
                          env={**os.environ, **SANITIZE_ENV})
    assert done.returncode == 0, f"{example.name} under ASan/UBSan exited {done.returncode}:\n{done.stderr[-4000:]}"
    assert done.stderr == "", done.stderr[-4000:]
    return done


def run_valgrind(example: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Run ``example`` under valgrind's memcheck (skipped, with the reason, where valgrind is not installed)."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed: only the ASan/UBSan check ran (an extra check, not a requirement)")
    done = subprocess.run([valgrind, "--error-exitcode=1", "--leak-check=full", str(example), *args],
                          capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
    assert done.returncode == 0, f"valgrind found errors:\n{done.stderr[-4000:]}"
    assert "ERROR SUMMARY: 0 errors" in done.stderr
    return done
