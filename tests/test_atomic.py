"""Tests of the atomic writer (:mod:`catapult.contract.atomic`) that every exported and written file goes through.

The references are the guarantees a user relies on, checked on the file system itself: a failed write keeps
the old bytes and leaves no temporary file; an existing file keeps its mode; two processes writing the same
file never leave (nor show a reader) anything but one writer's complete content.
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from catapult.contract import atomic as _atomic
from catapult.contract.atomic import write_bytes_atomic, write_text_atomic


def leftovers(folder: Path) -> list[str]:
    """Temporary files of the writer (``.NAME.*.tmp``) left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp"))


def test_new_file_is_written_whole_with_an_ordinary_mode(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "summary.json"
    assert write_text_atomic(target, "{}\n") is True
    assert target.read_bytes() == b"{}\n"
    # mkstemp creates 0600; an ordinary write (open(..., "w") under the usual umask 022) gives 0644.
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    assert leftovers(target.parent) == []


def test_unchanged_content_leaves_the_file_untouched(tmp_path: Path) -> None:
    target = tmp_path / "cart.csv"
    write_text_atomic(target, "t_s\n0\n")
    os.utime(target, ns=(1_000_000_000, 1_000_000_000))
    assert write_text_atomic(target, "t_s\n0\n") is False
    assert target.stat().st_mtime_ns == 1_000_000_000


def test_existing_file_keeps_its_mode(tmp_path: Path) -> None:
    target = tmp_path / "private.toml"
    target.write_text("old\n")
    target.chmod(0o600)
    write_text_atomic(target, "new\n")
    assert target.read_text() == "new\n" and stat.S_IMODE(target.stat().st_mode) == 0o600


@pytest.mark.parametrize("failing", ["fsync", "replace"])
def test_a_failing_write_keeps_the_old_file_and_leaves_no_temporary(failing: str, tmp_path: Path,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "MANIFEST.json"
    target.write_bytes(b"old content\n")

    def disk_full(*args: object, **kwargs: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_atomic.os, failing, disk_full)
    with pytest.raises(OSError, match="No space left"):
        write_bytes_atomic(target, b"new content that never lands\n")
    monkeypatch.undo()
    assert target.read_bytes() == b"old content\n"
    assert leftovers(tmp_path) == []


def test_an_interrupt_during_the_write_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Ctrl-C arrives as KeyboardInterrupt (a BaseException, not an Exception): the temporary is removed too.
    target = tmp_path / "cart_ode.casadi"
    target.write_bytes(b"old")

    def interrupted(*args: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(_atomic.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_bytes_atomic(target, b"new")
    monkeypatch.undo()
    assert target.read_bytes() == b"old" and leftovers(tmp_path) == []


#: Each writer process writes its own 256 kB block (large enough that a non-atomic write would be seen half
#: done) many times; a reader checks every read is one writer's whole block.
WRITER = """
import sys
from catapult.contract.atomic import write_bytes_atomic
target, letter, count = sys.argv[1], sys.argv[2].encode(), int(sys.argv[3])
for k in range(count):
    write_bytes_atomic(target, letter * 262144 + str(k % 2).encode())
"""


def test_two_processes_writing_the_same_file_leave_one_whole_content(tmp_path: Path) -> None:
    target = tmp_path / "attached.csv"
    write_bytes_atomic(target, b"a" * 262144 + b"0")
    writers = [subprocess.Popen([sys.executable, "-c", WRITER, str(target), letter, "40"])
               for letter in ("a", "b")]
    while any(w.poll() is None for w in writers):
        data = target.read_bytes()
        assert len(data) == 262145 and data[:262144] in (b"a" * 262144, b"b" * 262144), "a torn read"
    assert [w.wait(timeout=60) for w in writers] == [0, 0]
    data = target.read_bytes()
    assert data[:262144] in (b"a" * 262144, b"b" * 262144) and data[-1:] in (b"0", b"1")
    assert leftovers(tmp_path) == []
