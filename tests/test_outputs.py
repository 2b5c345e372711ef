"""Output folders (:mod:`catapult.cli.outputs`): refused before work when unusable; one run per folder."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import pytest

from catapult.cli.outputs import MARKER, check_output_folder, check_writable_folder, run_folder
from catapult.errors import UsageError


@pytest.fixture
def unwritable(tmp_path: Path) -> Path:
    """A folder this process cannot write in: read-only by mode, or (as root, whom modes do not stop) /sys."""
    if os.geteuid() != 0:
        folder = tmp_path / "read-only"
        folder.mkdir()
        folder.chmod(0o500)
        return folder
    folder = Path("/sys")
    try:
        fd, probe = tempfile.mkstemp(dir=folder)
    except OSError:
        return folder
    os.close(fd)
    os.unlink(probe)
    pytest.fail("/sys is writable here: no unwritable folder to test with")


def test_a_file_is_refused_naming_the_flag(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    target.write_text("x")
    with pytest.raises(UsageError, match=r"^--out .*a\.txt is a file: expected a folder$") as info:
        check_writable_folder(target, "--out")
    assert info.value.field == "--out"
    with pytest.raises(UsageError, match=r"lies below the file .*a\.txt"):
        check_writable_folder(target / "sub", "--out")


def test_an_unwritable_place_is_refused(unwritable: Path) -> None:
    with pytest.raises(UsageError, match=r"^--out .*: cannot write in .*: expected a writable folder$"):
        check_writable_folder(unwritable / "run", "--out")


def test_a_folder_of_someone_elses_files_is_refused(tmp_path: Path) -> None:
    (tmp_path / "thesis.tex").write_text("mine")
    with pytest.raises(UsageError, match="holds files that no catapult run wrote"):
        check_output_folder(tmp_path)
    check_output_folder(tmp_path / "new")  # new: fine
    (tmp_path / "empty").mkdir()
    check_output_folder(tmp_path / "empty")  # empty: fine


def test_a_run_replaces_the_previous_one_as_a_whole(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with run_folder(out, "first") as stage:
        (stage / "cart.csv").write_text("1")
        (stage / "fig.png").write_text("2")
    with run_folder(out, "second") as stage:
        (stage / "summary.json").write_text("3")
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "summary.json"])
    assert json.loads((out / MARKER).read_text()) == {"command": "second", "files": ["summary.json"]}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging folder left


def test_a_failed_or_interrupted_run_keeps_the_previous_one(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with run_folder(out, "first") as stage:
        (stage / "cart.csv").write_text("1")
    for exc in (RuntimeError("solver crashed"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), run_folder(out, "second") as stage:
            (stage / "half.csv").write_text("partial")
            raise exc
        assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "cart.csv"])
        assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def _racing_writer(out: str, tag: str, barrier, replies) -> None:  # a process of the test below
    try:
        with run_folder(out, "race") as stage:
            (stage / "summary.json").write_text(json.dumps({"tag": tag}))
            (stage / "data.csv").write_text(tag * 10_000)
            barrier.wait(timeout=60)  # both commit at the same moment
        replies.put((tag, "ok"))
    except BaseException as exc:  # reported to the test, which fails on it
        replies.put((tag, repr(exc)))


def test_two_processes_committing_the_same_folder_at_once_both_succeed(tmp_path: Path) -> None:
    # Two runs finishing together: both succeed and the folder holds one of them whole (its summary and its
    # data from the same run), with no staging folder left. Before the retry in the commit, one of the two
    # failed with "Directory not empty" in about one race out of six; 12 races make a miss unlikely.
    import multiprocessing

    context = multiprocessing.get_context("fork")
    for k in range(12):
        out = tmp_path / f"out{k}"
        barrier, replies = context.Barrier(2), context.Queue()
        writers = [context.Process(target=_racing_writer, args=(str(out), tag, barrier, replies)) for tag in "ab"]
        for w in writers:
            w.start()
        for w in writers:
            w.join(timeout=60)
        assert sorted(replies.get(timeout=5) for _ in writers) == [("a", "ok"), ("b", "ok")]
        tag = json.loads((out / "summary.json").read_text())["tag"]
        assert (out / "data.csv").read_text() == tag * 10_000
        assert json.loads((out / MARKER).read_text())["files"] == ["data.csv", "summary.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"out{k}" for k in sorted(range(12), key=str)]
