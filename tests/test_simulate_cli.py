"""Tests of ``catapult simulate`` (:mod:`catapult.simulate.cli`, mounted by ``catapult.cli``) and of the
files a launch writes.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from catapult.cli import main
from catapult.parameters import CatapultConfig, save_config, with_values
from catapult.profiles import ProfileTable
from catapult.simulate import SUMMARY_KEYS
from catapult.simulate.plots import FIGURES

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def run_cli(argv: list[str]) -> int:
    return main(argv)


@pytest.fixture(scope="module")
def json_run(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """One default ``catapult simulate --json`` run with figures, in a fresh interpreter so that stdout is
    the real file descriptor 1 (what a shell pipe sees), shared by the tests below."""
    out = tmp_path_factory.mktemp("simulate")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-m", "catapult.cli", "simulate", "--json", "--out", str(out)],
                          capture_output=True, text=True, env=env, timeout=300, check=False)
    return {"code": proc.returncode, "stdout": proc.stdout, "stderr": proc.stderr, "out": out}


def test_json_prints_exactly_one_object_with_the_summary_keys(json_run: dict) -> None:
    lines = [ln for ln in json_run["stdout"].splitlines() if ln.strip()]
    assert len(lines) == 1, json_run["stdout"]
    summary = json.loads(lines[0])
    assert tuple(summary) == SUMMARY_KEYS
    # The default launch releases and the cart stops on the braking section (the defaults are chosen so;
    # DESIGN's exit codes: 0 is success), so the process must exit 0.
    assert summary["released"] and summary["outcome"] == "stopped"
    assert json_run["code"] == 0, json_run["stderr"]
    assert json.loads((json_run["out"] / "summary.json").read_text()) == summary


def test_csv_and_figures_are_written(json_run: dict) -> None:
    out: Path = json_run["out"]
    with (out / "attached.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert {"t_s", "x_f_m", "theta_rad", "thrust_N", "gap_rear_left_m", "hook_X_N", "uav_height_m"} <= set(rows[0])
    assert float(rows[0]["t_s"]) == 0.0 and len(rows) > 100
    events = (out / "events.csv").read_text().splitlines()
    assert events[0] == "kind,phase,time_s,bracket_s,position_m,speed_mps,container" and len(events) >= 2
    for stem in FIGURES:
        png, svg = out / f"{stem}.png", out / f"{stem}.svg"
        assert png.read_bytes()[:8] == PNG_SIGNATURE and png.stat().st_size > 10_000
        assert svg.read_text()[:200].lstrip().startswith("<?xml") and "<svg" in svg.read_text()


def test_contact_exits_1_with_the_report_and_the_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    profile = ProfileTable("time_s", "acceleration_mps2", [0.0, 0.2, 0.25], [60.0, 60.0, 0.0],
                           meta={"written_by": "test"})
    path = profile.save(tmp_path / "hard_start.json")
    code = run_cli(["simulate", "--profile", str(path), "--json", "--no-figures", "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 1
    assert "rail contact at t = " in captured.err and "rear-" in captured.err
    summary = json.loads(captured.out)
    assert summary["contact"]["container"].startswith("rear-") and summary["outcome"] == "rail_contact"


@pytest.mark.parametrize(("values", "expected"), [
    ({"levitation.field_factor": 0.1}, "cannot levitate"),
    ({"track.braking_length_m": 1.0}, "too short"),
])
def test_rejected_configurations_exit_2_with_the_numbers(values: dict, expected: str, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "catapult.toml"
    save_config(with_values(CatapultConfig(), values), path)
    code = run_cli(["simulate", "--config", str(path), "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2
    assert expected in captured.err and any(ch.isdigit() for ch in captured.err)
    field = next(iter(values))
    assert field in captured.err or "levitation." in captured.err
    assert not (tmp_path / "out").exists()


def test_bad_inputs_exit_2_naming_the_field(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "bad.toml"
    config.write_text("[cart]\nmass_kg = -1.0\n")
    assert run_cli(["simulate", "--config", str(config), "--json"]) == 2
    captured = capsys.readouterr()
    assert "cart.mass_kg = -1.0" in captured.err
    reply = json.loads(captured.out)
    assert set(reply) == {"error", "exit_code"} and reply["exit_code"] == 2 and "cart.mass_kg" in reply["error"]
    profile = tmp_path / "bad.json"
    profile.write_text(json.dumps({"format": "catapult-profile/1", "quantity": "thrust_N", "axis": "distance",
                                   "knots": [0.0], "values": [1.0]}))
    assert run_cli(["simulate", "--profile", str(profile)]) == 2
    assert "axis = 'distance'" in capsys.readouterr().err
    assert run_cli(["simulate", "--profile", str(tmp_path / "missing.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_human_output_without_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = run_cli(["simulate", "--integrator", "rk", "--no-figures", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    # The default launch succeeds whichever integrator runs it (see test_every_integrator_gives_the_same_release).
    assert code == 0, captured.err
    assert "release_speed_mps" in captured.out and "integrator" in captured.out and "rk" in captured.out
    assert (tmp_path / "attached.csv").is_file() and not (tmp_path / "fig5_heights.png").exists()


def test_register_mounts_the_sub_command_on_any_parser() -> None:
    from catapult.simulate.cli import register

    parser = argparse.ArgumentParser(prog="catapult")
    simulate = register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["simulate", "--integrator", "idas", "--profile", "constant"])
    assert args.func is not None and args.integrator == "idas" and args.out is None  # out/simulate unless --json
    assert "--json" in simulate.format_help()


#: The documented type of each ``simulate --json`` key (the summary's docstring and README): a number where a
#: quantity exists in the run (``None`` where it does not, e.g. no release), names as strings, flags as bools.
SUMMARY_TYPES = {"min_gap_container": str, "contact": (dict, type(None)), "overrun": bool, "released": bool,
                 "outcome": str, "uav_outcome": (str, type(None)), "thrust_saturated": bool, "integrator": str}
OUTCOMES = {"stopped", "rail_contact", "overrun", "left_track", "time_limit"}


def check_summary_schema(summary: dict) -> None:
    assert tuple(summary) == SUMMARY_KEYS
    for key, value in summary.items():
        expected = SUMMARY_TYPES.get(key, (float, type(None)))
        assert isinstance(value, expected) and not (expected == (float, type(None)) and isinstance(value, bool)), (
            f"{key} = {value!r}: expected {expected}")
    assert summary["outcome"] in OUTCOMES
    if summary["contact"] is not None:
        assert {"time_s", "container", "position_m"} <= set(summary["contact"])


def test_json_schema_of_a_successful_launch(json_run: dict) -> None:
    summary = json.loads(json_run["stdout"])
    check_summary_schema(summary)
    # A released, stopped launch has every scalar of the release and of the stop.
    assert all(isinstance(summary[k], float) for k in ("release_time_s", "release_speed_mps", "cart_stop_time_s",
                                                        "uav_height_gain_1s_m", "uav_airspeed_at_release_mps"))


def test_json_schema_of_a_rail_contact(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    profile = ProfileTable("time_s", "acceleration_mps2", [0.0, 0.2, 0.25], [60.0, 60.0, 0.0],
                           meta={"written_by": "test"})
    path = profile.save(tmp_path / "hard_start.json")
    assert run_cli(["simulate", "--profile", str(path), "--json", "--no-figures", "--out", str(tmp_path / "o")]) == 1
    summary = json.loads(capsys.readouterr().out)
    check_summary_schema(summary)
    assert summary["released"] is False and summary["release_time_s"] is None
    assert isinstance(summary["contact"]["time_s"], float)


def test_an_integrator_failure_exits_1_with_its_status(monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    # DESIGN's exit codes: a failure during the run (here the integrator's, as SimulationError) is exit 1 with
    # the failure's own message on stderr and in the JSON reply, never a traceback nor exit 2.
    from catapult.simulate import SimulationError
    from catapult.simulate import cli as simulate_cli

    def failing(*args: object, **kwargs: object) -> None:
        raise SimulationError("cvodes failed in the attached phase: CV_CONV_FAILURE", phase="attached",
                              time_s=0.5, states=())

    monkeypatch.setattr(simulate_cli, "simulate_launch", failing)
    assert run_cli(["simulate", "--json"]) == 1
    captured = capsys.readouterr()
    assert "CV_CONV_FAILURE" in captured.err and "Traceback" not in captured.err
    reply = json.loads(captured.out)
    assert reply["exit_code"] == 1 and "CV_CONV_FAILURE" in reply["error"]
