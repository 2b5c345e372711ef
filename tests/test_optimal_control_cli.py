"""``catapult optimize`` (catapult.optimal_control.cli): outputs, the one JSON object, exit codes 0, 1, 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from catapult.errors import ExitCode
from catapult.optimal_control import reachable_speed_bound
from catapult.optimal_control.cli import main
from catapult.profiles import load_profile

KEYS = ("status", "objective", "release_speed_mps", "release_time_s", "release_position_m", "peak_accel_mps2",
        "min_gap_m", "setup_time_s", "solve_time_s", "iterations")


def _json(capfd: pytest.CaptureFixture[str]) -> tuple[dict, str]:
    out, err = capfd.readouterr()
    return json.loads(out), err  # the whole of stdout is one JSON object


def test_optimize_json_writes_profile_figures_and_verification(tmp_path: Path, capfd) -> None:
    code = main(["-N", "12", "--json", "--out", str(tmp_path)])
    reply, _ = _json(capfd)
    assert code == ExitCode.OK
    assert all(key in reply for key in KEYS)
    assert reply["status"] == "Solve_Succeeded" and reply["iterations"] > 0 and reply["setup_time_s"] > 0
    assert abs(reply["verification"]["release_speed_mismatch_mps"]) < 1e-3  # CVODES on the exported table
    table = load_profile(tmp_path / "profile.json")
    assert table.values[0] == 0.0 and table.knots[-1] == pytest.approx(reply["release_time_s"])
    for stem in ("launch_time", "launch_position"):
        for ext in ("png", "svg"):
            assert (tmp_path / f"{stem}.{ext}").stat().st_size > 10_000
    assert json.loads((tmp_path / "summary.json").read_text())["objective"] == pytest.approx(reply["objective"])


def test_fatrop_keeps_stdout_to_the_json(tmp_path: Path, capfd) -> None:
    code = main(["-N", "8", "--solver", "fatrop", "--json", "--no-figures", "--no-verify", "--out", str(tmp_path)])
    reply, _ = _json(capfd)
    assert code == ExitCode.OK and reply["solver"].startswith("fatrop")


def test_unreachable_target_exits_1_with_both_numbers(tmp_path: Path, capfd) -> None:
    code = main(["--target-speed", "100", "--json", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.REFUSED
    assert reply["exit_code"] == ExitCode.REFUSED and reply["target_speed_mps"] == 100.0
    assert reply["bound_mps"] == pytest.approx(reachable_speed_bound())
    assert "100" in err and f"{reply['bound_mps']:.6g}" in err


def test_solver_failure_exits_1(tmp_path: Path, capfd) -> None:
    # A smallest gap above the static gap of ~10 mm: no launch can keep every container that high.
    code = main(["-N", "8", "--min-gap-m", "0.02", "--json", "--no-figures", "--out", str(tmp_path)])
    reply, _ = _json(capfd)
    assert code == ExitCode.REFUSED and "status" in reply and "solver failed" in reply["error"]


@pytest.mark.parametrize(("argv", "named"), [
    (["-N", "1"], "argument -N: 1: expected an integer number of intervals >= 2"),
    (["--objective", "speed"], "--objective item 'speed': expected NAME[=WEIGHT]"),
    (["--target-speed", "-3"], "argument --target-speed: -3: expected a release speed in m/s > 0"),
    (["--config", "/nonexistent/config.toml"], "/nonexistent/config.toml: cannot read configuration"),
    (["--sweep", "speed=1:2:3"], "--sweep item 'speed=1:2:3': expected"),
    (["--min-gap-m", "0.04"], "max_gap_m = 0.03: expected a value above min_gap_m = 0.04"),
])
def test_bad_input_exits_2_naming_the_field(argv: list[str], named: str, tmp_path: Path, capfd) -> None:
    code = main([*argv, "--json", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.BAD_INPUT and reply["exit_code"] == ExitCode.BAD_INPUT
    assert named in reply["error"] and named in err


def test_bad_option_exits_2(capfd) -> None:
    assert main(["--solver", "snopt"]) == ExitCode.BAD_INPUT
    assert "invalid choice" in capfd.readouterr().err


def test_sweep_prints_the_table(tmp_path: Path, capfd) -> None:
    code = main(["--sweep", "target_speed=12:14:2,powered_length=8", "-N", "10", "--no-figures",
                 "--out", str(tmp_path)])
    out, _ = capfd.readouterr()
    assert code == ExitCode.OK
    assert "peak along-track acceleration [g]" in out and "L = 8 m" in out
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert [p["target_speed_mps"] for p in data["points"]] == [12.0, 14.0]
    assert all(p["success"] for p in data["points"])
    assert data["points"][0]["peak_accel_g"] < data["points"][1]["peak_accel_g"]
