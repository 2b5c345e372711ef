"""Output folders (:mod:`catapult.cli.outputs`): refused before work when unusable; one run per folder."""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

import pytest

from catapult.cli.outputs import (
    MARKER,
    check_output_folder,
    check_writable_folder,
    read_marker,
    run_folder,
    write_marker,
)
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
    # Runs of one sub-command replace each other (optimize and optimize --sweep share out/optimize).
    with run_folder(out, "catapult optimize") as stage:
        (stage / "cart.csv").write_text("1")
        (stage / "fig.png").write_text("2")
    with run_folder(out, "catapult optimize --sweep") as stage:
        (stage / "summary.json").write_text("3")
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "summary.json"])
    assert json.loads((out / MARKER).read_text()) == {"command": "catapult optimize --sweep",
                                                      "files": ["summary.json"]}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging folder left


def test_a_failed_or_interrupted_run_keeps_the_previous_one(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with run_folder(out, "catapult simulate") as stage:
        (stage / "cart.csv").write_text("1")
    for exc in (RuntimeError("solver crashed"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), run_folder(out, "catapult simulate") as stage:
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


@pytest.mark.slow  # 0.5-2 s: default suite budget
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


def test_a_reused_run_folder_holding_a_users_file_is_refused_and_the_file_kept(tmp_path: Path) -> None:
    # The marker lists what the run wrote; a file it does not list is a user's, and replacing the folder
    # would delete it (issue 21, item 3: `simulate --out runA` removed runA/notes.txt).
    out = tmp_path / "runA"
    with run_folder(out, "catapult simulate") as stage:
        (stage / "cart.csv").write_text("1")
        (stage / "figures").mkdir()
        (stage / "figures" / "gaps.png").write_text("2")
    assert json.loads((out / MARKER).read_text())["files"] == ["cart.csv", "figures/gaps.png"]
    for added in (out / "notes.txt", out / "figures" / "mine.svg", out / "empty-folder-of-mine"):
        if added.suffix:
            added.write_text("mine")
        else:
            added.mkdir()
        name = added.relative_to(out).as_posix()
        refusal = rf"^--out {out}: {name} was not written by the catapult run there"
        with pytest.raises(UsageError, match=refusal) as info, run_folder(out, "catapult simulate"):
            pytest.fail("the run started in a folder holding a user's file")
        assert info.value.field == "--out"
        assert added.exists() and (out / "cart.csv").read_text() == "1"
        if added.is_dir():
            added.rmdir()
        else:
            added.unlink()
    with run_folder(out, "catapult simulate") as stage:  # once the user's files are out, it is replaced again
        (stage / "summary.json").write_text("3")
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "summary.json"])


def test_a_folder_of_another_commands_run_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with run_folder(out, "catapult simulate") as stage:
        (stage / "cart.csv").write_text("1")
    with pytest.raises(UsageError, match=r"holds a run of `catapult simulate`: expected .* `catapult montecarlo` run"):
        check_output_folder(out, "--out", command="catapult montecarlo")
    check_output_folder(out, "--out", command="catapult simulate")  # its own command: fine


def test_an_owned_sub_folder_and_interrupted_atomic_writes_belong_to_the_run(tmp_path: Path) -> None:
    # A study owns chunks/ wholly (its chunk files are written one by one while it runs), and the temporary
    # file an atomic write of one of the run's files leaves when the process is killed is the run's too.
    out = tmp_path / "study"
    (out / "chunks").mkdir(parents=True)
    (out / "chunks" / "samples_000000000-000000003.json").write_text("{}")
    (out / "study.json").write_text("{}")
    (out / ".samples.csv.k2j3h4g5.tmp").write_text("half")
    write_marker(out, "catapult montecarlo", ["study.json", "samples.csv"], ["chunks"])
    assert read_marker(out) == {"command": "catapult montecarlo", "files": ["samples.csv", "study.json"],
                                "folders": ["chunks"]}
    check_output_folder(out, "--out", command="catapult montecarlo")
    (out / ".notes.txt.k2j3h4g5.tmp").write_text("a temporary of a file the run did not write")
    with pytest.raises(UsageError, match=r"\.notes\.txt\.k2j3h4g5\.tmp was not written by the catapult run"):
        check_output_folder(out, "--out", command="catapult montecarlo")


@pytest.mark.parametrize("text", ["not json", "[1, 2]", '{"command": "catapult simulate", "files": "cart.csv"}'])
def test_a_marker_that_is_not_a_run_marker_is_refused(tmp_path: Path, text: str) -> None:
    (tmp_path / MARKER).write_text(text)
    (tmp_path / "thesis.tex").write_text("mine")
    refusal = rf"^--out {tmp_path}: its {re.escape(MARKER)} is (unreadable|not a catapult run marker)"
    with pytest.raises(UsageError, match=refusal):
        check_output_folder(tmp_path)


@pytest.mark.parametrize("entry", ["../outside.txt", "/etc/passwd"])
def test_a_marker_listing_a_path_outside_its_folder_is_refused(tmp_path: Path, entry: str) -> None:
    # A crafted marker must not make a run copy or claim files outside its folder.
    (tmp_path / MARKER).write_text(json.dumps({"command": "catapult derive", "files": [entry]}))
    with pytest.raises(UsageError, match=rf"lists {re.escape(repr(entry))}: expected paths inside the folder"):
        read_marker(tmp_path)


def test_a_link_to_a_run_folder_stays_a_link_and_the_folder_it_names_gets_the_run(tmp_path: Path) -> None:
    real, link = tmp_path / "real", tmp_path / "link"
    real.mkdir()
    link.symlink_to(real)
    with run_folder(link, "catapult simulate") as stage:
        (stage / "summary.json").write_text("{}")
    assert link.is_symlink() and (real / "summary.json").is_file()
    assert read_marker(real)["files"] == ["summary.json"]


def test_the_current_folder_or_one_holding_it_is_refused_before_any_work(tmp_path: Path,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    # A run replaces its folder as a whole: the current folder (or a parent of it) cannot be replaced under the
    # shell that stands in it.
    inner = tmp_path / "d"
    inner.mkdir()
    monkeypatch.chdir(inner)
    for path in (".", str(tmp_path)):
        with pytest.raises(UsageError, match="holds the current folder: expected a folder inside it"):
            check_output_folder(path, "--out", "catapult simulate")
    assert check_output_folder(".", "--out", "catapult montecarlo", whole=False) == Path(".")  # a study writes into it
