"""The ``catapult`` command as a whole: --version, --help, exit codes, the error hierarchy, Ctrl-C, internal errors.

Expected values come from ``docs/architecture.md`` (exit codes 0, 1, 2, 130; an internal error never poses as 2), from
``pyproject.toml`` (the version) and from ``derivation.paper.discrepancies()`` (the demo's count).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from catapult import cli
from catapult.errors import CatapultError, CatapultInputError, ExitCode, UsageError
from catapult.model.parameters import ConfigError
from catapult.model.profiles import ProfileError
from catapult.optimal_control.errors import InfeasibleTarget, ProblemError, SolverFailed
from catapult.simulate.errors import InputRejected, SimulationError

ROOT = Path(__file__).resolve().parents[1]
SUBCOMMANDS = ("derive", "simulate", "optimize", "demo")


def test_exit_codes_are_those_of_design() -> None:
    # The documented 0, 1, 2 and 130; 3 for a bug (never posing as 2) and 141 for a closed pipe (the shells' SIGPIPE).
    assert {c.name: int(c) for c in ExitCode} == {"OK": 0, "REFUSED": 1, "BAD_INPUT": 2, "INTERNAL": 3,
                                                  "INTERRUPTED": 130, "PIPE_CLOSED": 141}


def test_version_is_the_project_version(capsys: pytest.CaptureFixture[str]) -> None:
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"catapult {version}"


def test_help_lists_each_subcommand_with_a_line_and_the_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in SUBCOMMANDS:
        line = next(ln for ln in out.splitlines() if ln.strip().startswith(name + " "))
        assert len(line.split(name, 1)[1].strip()) > 20, line  # a one-line description beside the name
    for code in ExitCode:
        assert any(ln.split()[:1] == [str(int(code))] for ln in out.splitlines()), code
    for name in SUBCOMMANDS:
        assert cli.main([name, "--help"]) == 0
        assert "exit codes:" in capsys.readouterr().out


@pytest.mark.slow  # a fresh interpreter: about 1 s
def test_the_parser_is_built_without_matplotlib() -> None:
    # Every command builds every sub-command's parser; the figures' module (matplotlib, about 1 s of imports) is
    # imported only where figures are drawn, so `catapult --help` and the commands under --no-figures skip it.
    code = ("import sys; from catapult.cli.app import build_parser; build_parser(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("kind", [ConfigError, ProfileError, InputRejected, ProblemError, UsageError])
def test_every_input_error_is_one_kind_mapped_to_2(kind: type) -> None:
    assert issubclass(kind, CatapultInputError) and issubclass(kind, ValueError)
    assert kind("x").exit_code is ExitCode.BAD_INPUT


@pytest.mark.parametrize("kind", [SimulationError, InfeasibleTarget, SolverFailed])
def test_run_errors_map_to_1(kind: type) -> None:
    assert issubclass(kind, CatapultError) and not issubclass(kind, CatapultInputError)
    assert kind.exit_code is ExitCode.REFUSED


def _raising(exc: BaseException):
    def fail(*args: object, **kwargs: object) -> None:
        raise exc
    return fail


def test_ctrl_c_is_one_line_and_130(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import catapult.cli.simulate as simulate_cli

    monkeypatch.setattr(simulate_cli, "simulate_launch", _raising(KeyboardInterrupt()))
    assert cli.main(["simulate", "--json"]) == 130
    captured = capsys.readouterr()
    assert captured.err == "catapult simulate: interrupted\n"
    assert json.loads(captured.out) == {"error": "interrupted", "exit_code": 130}


def test_internal_error_shows_the_traceback_and_exits_3(monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    import catapult.cli.simulate as simulate_cli

    # A bare ValueError from inside is a bug, not bad input: it must not pose as exit 2.
    monkeypatch.setattr(simulate_cli, "simulate_launch", _raising(ValueError("boom")))
    assert cli.main(["simulate", "--json"]) == 3
    captured = capsys.readouterr()
    assert "Traceback (most recent call last)" in captured.err and "ValueError: boom" in captured.err
    assert "internal error" in captured.err.splitlines()[-1]
    assert json.loads(captured.out)["exit_code"] == 3


@pytest.mark.slow
def test_interrupted_derive_leaves_no_temporary_files(tmp_path: Path) -> None:
    # --out is staged beside the target (.generated.XXXX.tmp) and moved into place whole: interrupted while the
    # stage is being written, neither the target nor a staging folder nor a temporary file is left.
    out = tmp_path / "generated"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "catapult.cli", "derive", "--out", str(out)], cwd=tmp_path,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while (not list(tmp_path.glob(".generated.*.tmp/cart_ode.casadi")) and proc.poll() is None
           and time.monotonic() < deadline):
        time.sleep(0.02)  # interrupt while the artifacts are being written
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "catapult derive: interrupted" and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_derive_reports_then_removes_leftover_temporaries(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    # Leftovers of an interrupted derive exist only in the checkout's generated/, written in place (any other
    # --out is staged and replaced whole): a copy of it stands in for the checkout's folder here.
    import shutil

    from catapult.cli import derive as derive_command
    from derivation import command, export

    copy = tmp_path / "generated"
    shutil.copytree(export.GENERATED_DIR, copy, ignore=shutil.ignore_patterns("build"))
    monkeypatch.setattr(command, "checkout_generated_dir", lambda: copy)
    monkeypatch.setattr(derive_command, "prebuild_model_library", lambda: None)
    leftover = copy / "c" / ".catapult_model.c.k2j3h4g5.tmp"  # as write_bytes_atomic names them
    leftover.write_text("half written")
    assert cli.main(["derive", "--check"]) == ExitCode.REFUSED
    assert f"{leftover} is a temporary file left by an interrupted" in capsys.readouterr().err
    assert leftover.exists()  # --check writes nothing
    monkeypatch.setattr(export, "export", lambda out_dir: export.ExportResult(out_dir, "0" * 12, {}, []))
    assert cli.main(["derive"]) == ExitCode.OK
    assert not leftover.exists()
    assert "Removed 1 temporary file(s)" in capsys.readouterr().out


@pytest.mark.parametrize("check", [[], ["--check"]])
def test_derive_out_naming_a_file_exits_2_before_deriving(check: list[str], tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    from derivation import report

    monkeypatch.setattr(report, "derivation_report", _raising(AssertionError("derived before the check")))
    target = tmp_path / "notes.txt"
    target.write_text("mine")
    assert cli.main(["derive", *check, "--out", str(target)]) == ExitCode.BAD_INPUT
    assert capsys.readouterr().err == f"catapult derive: --out {target} is a file: expected a folder\n"
    assert target.read_text() == "mine"


def test_demo_counts_what_it_lists() -> None:
    from derivation import paper
    from derivation.command import paper_check

    checked = paper_check()
    assert checked.total == len(paper.discrepancies())
    assert len(checked.lines) == checked.total  # one line for every discrepancy counted


@pytest.mark.slow
def test_ctrl_c_during_a_solve_is_an_interruption_not_a_solver_failure(tmp_path: Path) -> None:
    # IPOPT turns the KeyboardInterrupt into NonIpopt_Exception_Thrown; the command must still say "interrupted".
    out = tmp_path / "optimize"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "catapult.cli", "optimize", "-N", "100", "--json", "--progress",
                             "--no-figures", "--out", str(out)], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    lines = []
    for line in proc.stderr:
        lines.append(line)
        if "solving with" in line:
            time.sleep(0.3)
            proc.send_signal(signal.SIGINT)
            break
    rest, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, "".join(lines) + err
    assert err.strip().splitlines()[-1] == "catapult optimize: interrupted"
    assert json.loads(rest) == {"error": "interrupted", "exit_code": 130}
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no output folder, no staging folder


def test_demo_out_that_cannot_be_used_exits_2_before_any_work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    from derivation import paper

    monkeypatch.setattr(paper, "discrepancies", _raising(AssertionError("worked before checking --out")))
    target = tmp_path / "plot.png"
    target.write_bytes(b"png")
    assert cli.main(["demo", "--out", str(target / "demo")]) == ExitCode.BAD_INPUT
    assert capsys.readouterr().err == (f"catapult demo: --out {target / 'demo'} lies below the file {target}: "
                                       "expected a folder\n")


@pytest.mark.slow
def test_a_reader_that_closes_the_pipe_stops_the_command_quietly(tmp_path: Path) -> None:
    # `catapult simulate | head -1`: the reader goes away before the summary is printed; the command stops with
    # the SIGPIPE convention (128 + 13) and no traceback, like a command killed by the signal.
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "catapult.cli", "simulate", "--no-figures", "--out",
                             str(tmp_path / "out")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == ExitCode.PIPE_CLOSED == 141
    assert "Traceback" not in err and "internal error" not in err


@pytest.mark.slow  # a fresh interpreter: about 1 s
def test_the_command_line_starts_without_scipy() -> None:
    # SciPy's statistics take about 0.9 s to import; the studies import them when a study samples or
    # summarises, so `catapult simulate` or `optimize` (and --help) do not pay for them. Reference: the
    # interpreter's own record of what was imported.
    code = ("import sys\nfrom catapult.cli import build_parser\nbuild_parser()\nimport catapult.studies\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'scipy')\nassert not bad, bad[:5]\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr


_STUDY_TOML = """[uncertainty]
"launch.acceleration_mps2" = { distribution = "normal", sd = 1.0 }
"uav.cg_x_m" = { distribution = "truncated_normal", sd = 0.005, lower = -0.01, upper = 0.01 }

[requirements]
min_release_speed_mps = 15.0
"""


def _montecarlo(tmp_path: Path, out: Path, *extra: str) -> list[str]:
    study = tmp_path / "study.toml"
    study.write_text(_STUDY_TOML)
    return [sys.executable, "-m", "catapult.cli", "montecarlo", "--samples", "60", "--seed", "1", "--uncertainty",
            str(study), "--chunk-size", "3", "--no-figures", "--out", str(out), *extra]


def _ctrl_c_after_first_chunk(command: list[str], out: Path, delay_s: float) -> tuple[int, str]:
    """Run ``command``, and once its first chunk is on disk send SIGINT to its whole process group after
    ``delay_s``, as Ctrl-C in a terminal does (the workers of a local cluster get it too)."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while not any((out / "chunks").glob("samples_*.json")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(delay_s)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.mark.slow
@pytest.mark.parametrize(("workers", "delays"), [("1", (0.0, 0.03, 0.1)), ("2", (0.2,))])
def test_ctrl_c_stops_a_study_at_whole_samples_and_resume_gives_the_same_table(tmp_path: Path, workers: str,
                                                                               delays: tuple[float, ...]) -> None:
    # Reference: the same study run without interruption. Before the fix, in-process (--workers 1) the
    # KeyboardInterrupt raised inside CasADi became an integrator failure ("rhs failed: KeyboardInterrupt"
    # and an input dump on stderr) and the study went on to exit 0 about 3 times in 4; with local workers
    # each worker printed its own traceback.
    reference = tmp_path / "reference"
    done = subprocess.run(_montecarlo(tmp_path, reference, "--workers", "1"), capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"}, check=False)
    assert done.returncode == 0, done.stderr
    for k, delay in enumerate(delays):
        out = tmp_path / f"interrupted{k}"
        code, err = _ctrl_c_after_first_chunk(_montecarlo(tmp_path, out, "--workers", workers), out, delay)
        lines = [line for line in err.splitlines() if not line.startswith("montecarlo: ")]  # progress lines
        assert code == ExitCode.INTERRUPTED, err
        assert lines == [f"catapult montecarlo: interrupted; the finished chunks are in {out / 'chunks'}: run the "
                         "same command with --resume to complete the study"], err
        assert not (out / "samples.csv").exists()
        resumed = subprocess.run(_montecarlo(tmp_path, out, "--workers", "1", "--resume"), capture_output=True,
                                 text=True, env={**os.environ, "MPLBACKEND": "Agg"}, check=False)
        assert resumed.returncode == 0, resumed.stderr
        assert (out / "samples.csv").read_bytes() == (reference / "samples.csv").read_bytes()


def test_gaps_and_clearances_read_in_millimetres_other_lengths_in_metres() -> None:
    # What a person reads: 6.61718 mm, not 0.00661718 m; a release position stays in metres; JSON is untouched
    # (format_value is the human output only).
    from catapult.cli.terminal import format_value

    assert format_value("min_gap_m", 0.00661718) == "6.61718 mm"
    assert format_value("min_clearance_m", -0.0049) == "-4.9 mm"
    assert format_value("release_position_m", 7.95) == "7.95 m"
    assert format_value("release_speed_mps", 15.0) == "15 m/s"
