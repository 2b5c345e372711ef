"""``catapult montecarlo``'s output folder and options: refused (exit 2, one line) before anything is written.

Issue 21, items 2 and 6: the study wrote into ``/``, into the checkout's ``generated/``, into a ``simulate``
folder and over a user's ``samples.csv``; ``--out`` at a file, a malformed or unreachable ``--scheduler``,
``--parquet`` without pyarrow, a huge ``--samples`` or ``--workers`` failed late (exit 3, or after
``study.json`` and ``chunks/`` were written). Each refusal is checked against the folder left as it was.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import tempfile
from pathlib import Path

import pytest
import tomli_w

from catapult.cli import main
from catapult.cli.outputs import MARKER, run_folder
from catapult.studies import engine, montecarlo

STUDY = {"uncertainty": {"launch.acceleration_mps2": {"distribution": "normal", "sd": 1.0}}}


@pytest.fixture
def study_file(tmp_path: Path) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(tomli_w.dumps(STUDY))
    return path


@pytest.fixture
def no_launch(monkeypatch: pytest.MonkeyPatch) -> None:
    """A refusal must come before any launch: a launch fails the test."""
    monkeypatch.setattr(montecarlo, "run_chunk", lambda *a, **k: pytest.fail("launched before the refusal"))


def _montecarlo(study_file: Path, out: Path, *extra: str, samples: int = 2) -> list[str]:
    engine_options = [] if {"--scheduler", "--workers"} & set(extra) else ["--workers", "1"]
    return ["montecarlo", "--samples", str(samples), "--seed", "1", "--uncertainty", str(study_file),
            *engine_options, "--no-figures", "--out", str(out), *extra]


def _refused(capsys: pytest.CaptureFixture[str], *fragments: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("catapult montecarlo: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_folder_that_is_not_the_studys_is_refused(tmp_path: Path, study_file: Path, no_launch: None,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    from derivation.command import checkout_generated_dir

    users = tmp_path / "mine"
    users.mkdir()
    (users / "samples.csv").write_text("my own table\n")
    (users / "statistics.json").write_text("{}\n")
    simulated = tmp_path / "simulated"
    with run_folder(simulated, "catapult simulate") as stage:
        (stage / "summary.json").write_text("{}")
    generated = checkout_generated_dir()
    assert generated is not None and any(generated.iterdir())  # the tests run from the checkout
    cases = [(users, "holds files that no catapult run wrote"), (Path("/"), "holds files that no catapult run wrote"),
             (generated, "holds files that no catapult run wrote"),
             (simulated, "holds a run of `catapult simulate`: expected a new or empty folder, or the folder of an "
                         "earlier `catapult montecarlo` run")]
    for folder, says in cases:
        before = _tree(folder) if folder != Path("/") else sorted(os.listdir("/"))
        assert main(_montecarlo(study_file, folder)) == 2
        _refused(capsys, f"--out {folder}", says)
        assert (_tree(folder) if folder != Path("/") else sorted(os.listdir("/"))) == before


def test_out_at_a_file_below_a_file_or_where_writes_fail_is_refused(tmp_path: Path, study_file: Path,
                                                                    no_launch: None,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    taken = tmp_path / "taken.csv"
    taken.write_text("x")
    assert main(_montecarlo(study_file, taken)) == 2
    _refused(capsys, f"--out {taken} is a file: expected a folder")
    assert main(_montecarlo(study_file, taken / "run")) == 2
    _refused(capsys, f"--out {taken / 'run'} lies below the file {taken}: expected a folder")
    # A folder in which writes fail: read-only by mode, or (as root, whom modes do not stop) /sys, a real
    # file system on which creating a file fails with EACCES or EROFS for root as well.
    if os.geteuid() != 0:
        unwritable = tmp_path / "read-only"
        unwritable.mkdir()
        unwritable.chmod(0o500)
    else:
        unwritable = Path("/sys")
        with pytest.raises(OSError):
            os.close(tempfile.mkstemp(dir=unwritable)[0])
    assert main(_montecarlo(study_file, unwritable / "study")) == 2
    _refused(capsys, f"--out {unwritable / 'study'}: cannot write in {unwritable}", "expected a writable folder")


def test_the_study_folder_is_marked_and_resumed_but_a_users_file_in_it_is_refused(
        tmp_path: Path, study_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "study"
    assert main(_montecarlo(study_file, out)) == 0
    marker = json.loads((out / MARKER).read_text())
    assert marker == {"command": "catapult montecarlo", "files": ["samples.csv", "statistics.json", "study.json"],
                      "folders": ["chunks"]}
    assert {p.name for p in out.iterdir()} == {MARKER, "chunks", *marker["files"]}
    # What it says it wrote is what the folder holds (less the marker), no file left unsaid.
    said = capsys.readouterr().out
    assert "wrote study.json, samples.csv, statistics.json and chunks/ to" in said
    table = (out / "samples.csv").read_bytes()
    assert main(_montecarlo(study_file, out, "--resume")) == 0  # its own folder: resumed, nothing to launch
    assert (out / "samples.csv").read_bytes() == table
    assert main(_montecarlo(study_file, out)) == 2  # without --resume: the study there is kept
    _refused(capsys, "already holds a study; pass --resume")
    (out / "chunks" / "samples_000000005-000000006.json").write_text("{}")  # chunks/ is the study's own
    (out / "chunks" / "samples_000000005-000000006.json").unlink()
    (out / "notes.txt").write_text("mine")
    assert main(_montecarlo(study_file, out, "--resume")) == 2
    _refused(capsys, f"--out {out}: notes.txt was not written by the catapult run there")
    assert (out / "notes.txt").read_text() == "mine" and (out / "samples.csv").read_bytes() == table


def test_an_interrupted_study_resumes_in_its_own_folder(tmp_path: Path, study_file: Path,
                                                        monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    # The marker is written before the study's first file and owns chunks/: an interrupted study's folder is
    # its own, and --resume launches only the samples of the chunk that did not finish.
    real = montecarlo.run_chunk
    calls: list[list[int]] = []

    def interrupted_second(*args: object, **kwargs: object) -> object:
        calls.append(list(args[2]))  # type: ignore[call-overload]
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(montecarlo, "run_chunk", interrupted_second)
    out = tmp_path / "study"
    argv = _montecarlo(study_file, out, "--chunk-size", "2", samples=4)
    assert main(argv) == 130
    assert "run the same command with --resume" in capsys.readouterr().err
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["samples_000000000-000000001.json"]
    monkeypatch.setattr(montecarlo, "run_chunk", real)
    assert main([*argv, "--resume", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["computed"] == 2
    assert len((out / "samples.csv").read_text().splitlines()) == 1 + 4


def _closed_port() -> int:
    with socket.socket() as s:  # bound then closed: nothing listens there
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(("address", "says"), [
    ("notaurl", "--scheduler 'notaurl': expected [SCHEME://]HOST:PORT"),
    ("http://127.0.0.1:8786", "--scheduler 'http://127.0.0.1:8786': expected [SCHEME://]HOST:PORT"),
    ("tcp://127.0.0.1:notaport", "expected [SCHEME://]HOST:PORT"),
    ("tcp://127.0.0.1:{closed}", "cannot connect to a Dask scheduler there"),
])
def test_a_malformed_or_unreachable_scheduler_is_refused_before_anything_is_written(
        address: str, says: str, tmp_path: Path, study_file: Path, no_launch: None,
        capsys: pytest.CaptureFixture[str]) -> None:
    address = address.format(closed=_closed_port())
    out = tmp_path / "study"
    assert main(_montecarlo(study_file, out, "--scheduler", address)) == 2
    _refused(capsys, says)
    assert not out.exists()


@pytest.mark.parametrize("address", ["notaurl", "http://127.0.0.1:8786", "tcp://127.0.0.1:{closed}"])
def test_a_sweep_on_a_bad_scheduler_is_refused_before_solving(address: str, tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    import importlib

    sweep = importlib.import_module("catapult.optimal_control.sweep")
    monkeypatch.setattr(sweep, "LaunchOptimizer", lambda *a, **k: pytest.fail("solved before the refusal"))
    address = address.format(closed=_closed_port())
    assert main(["optimize", "--sweep", "target_speed=12:14:2", "--scheduler", address, "--out",
                 str(tmp_path / "sweep")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("catapult optimize: --scheduler ") and address in err, err
    assert "expected [SCHEME://]HOST:PORT" in err or "cannot connect to a Dask scheduler there" in err
    assert not (tmp_path / "sweep").exists()


def test_scheduler_addresses_of_every_dask_form_are_accepted() -> None:
    # The forms distributed.comm parses (an address without a scheme is tcp); the port's answer is not asked.
    for address in ("tcp://10.0.0.5:8786", "10.0.0.5:8786", "tls://sched.example.org:8786", "tcp://[::1]:8786"):
        assert engine.check_scheduler(address, connect=False) == address


def test_parquet_without_pyarrow_is_refused_before_any_launch(tmp_path: Path, study_file: Path, no_launch: None,
                                                              monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    # sys.modules[name] = None makes `import name` raise ImportError, as on a machine without pyarrow.
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    out = tmp_path / "study"
    assert main(_montecarlo(study_file, out, "--parquet")) == 2
    _refused(capsys, "--parquet: pyarrow is not installed")
    assert not out.exists()


def test_samples_and_workers_are_bounded(tmp_path: Path, study_file: Path, no_launch: None,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "study"
    assert main(_montecarlo(study_file, out, samples=montecarlo.MAX_SAMPLES + 1)) == 2
    _refused(capsys, f"--samples = {montecarlo.MAX_SAMPLES + 1}: expected at most {montecarlo.MAX_SAMPLES}")
    bound = engine.WORKERS_PER_CORE * (os.cpu_count() or 1)  # a bound tied to this machine's cores
    assert main(_montecarlo(study_file, out, "--workers", str(bound + 1))) == 2
    _refused(capsys, f"--workers = {bound + 1}: expected at most {bound} worker processes")
    assert not out.exists()
    assert main(["optimize", "--sweep", "target_speed=12:14:2", "--workers", str(bound + 1), "--out",
                 str(out)]) == 2
    assert f"--workers = {bound + 1}: expected at most {bound}" in capsys.readouterr().err
    assert not out.exists()


def test_an_unknown_controller_is_refused_before_any_launch(tmp_path: Path, study_file: Path, no_launch: None,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(_montecarlo(study_file, tmp_path / "mc", "--controller", "pid")) == 2
    assert "--controller" in capsys.readouterr().err


@pytest.mark.slow
def test_controller_studies_report_the_release_speed_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                                            ) -> None:
    # Reference: a study of the motor's force factor alone (sd 3 %): open loop the release speed moves with it
    # (energy balance: dv / v = dk / 2, so some 0.2 m/s at 1 sd), under the LQR and the MPC it stays within
    # 0.05 m/s.
    study = tmp_path / "study.toml"
    study.write_text(tomli_w.dumps({"uncertainty": {"motor.force_factor": {"distribution": "normal",
                                                                           "relative_sd": 0.03}}}))
    replies = {}
    for choice in ("none", "lqr", "mpc"):
        assert main(_montecarlo(study, tmp_path / choice, "--controller", choice, "--json", samples=4)) == 0
        replies[choice] = json.loads(capsys.readouterr().out)["release_speed_error"]
    for law in ("lqr", "mpc"):
        assert replies[law]["within_tolerance"] == 4
        assert replies["none"]["abs_quantile_0.99_mps"] > 5 * replies[law]["abs_quantile_0.99_mps"]
    assert replies["mpc"]["controller"]["failures"] == 0 and replies["mpc"]["controller"]["max_compute_s"] > 0
