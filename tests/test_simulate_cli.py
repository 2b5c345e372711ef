"""Tests of ``catapult simulate`` (:mod:`catapult.cli.simulate`, mounted by ``catapult.cli``) and of the
files a launch writes.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from catapult.cli import main
from catapult.model.parameters import CatapultConfig, save_config, with_values
from catapult.model.profiles import ProfileTable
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
    # the documented exit codes: 0 is success), so the process must exit 0.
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
    assert set(reply) == {"error", "exit_code", "field"} and reply["exit_code"] == 2
    assert reply["field"] == "cart.mass_kg"
    assert "cart.mass_kg" in reply["error"]
    profile = tmp_path / "bad.json"
    profile.write_text(json.dumps({"format": "catapult-profile/1", "quantity": "thrust_N", "axis": "distance",
                                   "knots": [0.0], "values": [1.0]}))
    assert run_cli(["simulate", "--profile", str(profile), "--json"]) == 2
    assert "axis = 'distance'" in capsys.readouterr().err
    assert run_cli(["simulate", "--profile", str(tmp_path / "missing.json"), "--json"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_human_output_without_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = run_cli(["simulate", "--integrator", "rk", "--no-figures", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    # The default launch succeeds whichever integrator runs it (see test_every_integrator_gives_the_same_release).
    assert code == 0, captured.err
    assert "release_speed_mps" in captured.out and "integrator" in captured.out and "rk" in captured.out
    assert (tmp_path / "attached.csv").is_file() and not (tmp_path / "fig5_heights.png").exists()
    # For a person: no None, no 17-digit floats, a unit on every number of a quantity with one.
    assert "None" not in captured.out
    for number in re.findall(r"\d+\.\d+", captured.out):
        assert len(number.replace(".", "").lstrip("0")) <= 6, number
    for line in captured.out.splitlines():
        key, _, value = line.partition(" ")
        if key.endswith(("_s", "_mps", "_m", "_g", "_rad", "_N")) and value.strip() != "-":
            assert value.split()[1] in {"s", "m/s", "m", "g", "rad", "N", "mm"}, line
            assert (value.split()[1] == "mm") == ("gap" in key or "clearance" in key), line
    assert "release_speed_mps            15.3362 m/s" in captured.out  # sqrt(2 * 8 m * 14.7 m/s^2) = 15.336 m/s


def test_json_without_out_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert run_cli(["simulate", "--json", "--integrator", "rk"]) == 0
    assert json.loads(capsys.readouterr().out)["released"] is True
    assert list(tmp_path.iterdir()) == []


def test_unusable_out_is_refused_before_integrating(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    import catapult.cli.simulate as simulate_cli

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("integrated before checking --out")

    monkeypatch.setattr(simulate_cli, "simulate_launch", never)
    target = tmp_path / "taken.txt"
    target.write_text("x")
    assert run_cli(["simulate", "--out", str(target / "run"), "--json"]) == 2
    captured = capsys.readouterr()
    expected = f"catapult simulate: --out {target / 'run'} lies below the file {target}: expected a folder\n"
    assert captured.err == expected
    assert json.loads(captured.out)["field"] == "--out"


def test_a_run_folder_holding_a_users_file_is_refused_before_integrating(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # Issue 21, item 3: `simulate --out runA` deleted runA/notes.txt when it replaced the earlier run.
    import catapult.cli.simulate as simulate_cli
    from catapult.cli.outputs import run_folder

    out = tmp_path / "runA"
    with run_folder(out, "catapult simulate") as stage:  # an earlier run of simulate
        (stage / "summary.json").write_text("{}")
    (out / "notes.txt").write_text("my notes")
    monkeypatch.setattr(simulate_cli, "simulate_launch", lambda *a, **k: pytest.fail("integrated before the check"))
    assert run_cli(["simulate", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (
        f"catapult simulate: --out {out}: notes.txt was not written by the catapult run there (its .catapult-run.json "
        "does not list it): move it out of the folder, or choose another folder\n")
    assert (out / "notes.txt").read_text() == "my notes" and (out / "summary.json").is_file()


def test_a_config_holding_a_study_reaches_the_launch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Issue 21, item 7: `simulate --config` on the file holding the README's [uncertainty] table exited 2
    # ("unknown group"); the configuration in it now reaches the launch (stopped there: the test is the loading).
    import catapult.cli.simulate as simulate_cli

    path = tmp_path / "study.toml"
    path.write_text('[cart]\nmass_kg = 4.5\n\n[uncertainty]\n"cart.mass_kg" = { distribution = "normal", sd = 0.1 }\n'
                    "\n[requirements]\nmin_gap_m = 0.002\n")
    seen = []

    def stop(config: object, *args: object, **kwargs: object) -> None:
        seen.append(config)
        raise KeyboardInterrupt

    monkeypatch.setattr(simulate_cli, "simulate_launch", stop)
    assert run_cli(["simulate", "--json", "--config", str(path)]) == 130
    assert [c.cart.mass_kg for c in seen] == [4.5]


@pytest.mark.slow
def test_an_output_folder_holds_one_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert run_cli(["simulate", "--integrator", "rk", "--out", str(out)]) == 0
    assert {"cart.csv", "uav.csv", "fig5_heights.png"} <= {p.name for p in out.iterdir()}
    # A run that ends in rail contact has no cart.csv or uav.csv, and --no-figures writes no figures: nothing of
    # the first run may stay beside its summary.
    profile = ProfileTable("time_s", "acceleration_mps2", [0.0, 0.2, 0.25], [60.0, 60.0, 0.0]).save(tmp_path / "p.json")
    assert run_cli(["simulate", "--profile", str(profile), "--no-figures", "--out", str(out)]) == 1
    assert "rail contact at t = " in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [".catapult-run.json", "attached.csv", "events.csv", "summary.json"])
    assert json.loads((out / "summary.json").read_text())["released"] is False


def test_saturated_thrust_is_named_with_the_limit(tmp_path: Path) -> None:
    from catapult.cli.simulate import outcome_message
    from catapult.simulate import simulate_launch

    config = CatapultConfig()
    limit = config.motor.max_force_N
    mass = config.cart.mass_kg + config.uav.mass_kg
    accel = 1.5 * limit / mass  # Newton: 1.5 times what the motor's largest force gives the pair
    profile = ProfileTable("time_s", "acceleration_mps2", [0.0, 0.1, 0.11], [accel, accel, 1.0])
    result = simulate_launch(config, profile, integrator="rk")
    assert result.summary["thrust_saturated"] is True and result.summary["max_thrust_N"] == limit
    message = outcome_message(result)
    assert f"the motor thrust saturated at motor.max_force_N = {limit:.6g} N" in message
    assert message.startswith("rail contact at t = ")  # the pitch-up of a saturated start sets the rear down


def test_register_mounts_the_sub_command_on_any_parser() -> None:
    from catapult.cli.simulate import register

    parser = argparse.ArgumentParser(prog="catapult")
    simulate = register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["simulate", "--integrator", "idas", "--profile", "constant"])
    assert args.func is not None and args.integrator == "idas" and args.out is None  # out/simulate unless --json
    assert "--json" in simulate.format_help()


@pytest.mark.slow  # a long UAV flight in a subprocess
def test_a_uav_that_comes_down_is_reported_with_when_and_where(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                                               ) -> None:
    # Released at 12 m/s the default UAV's lift is far below its weight (tests/test_simulate_outcomes.py): with
    # neutral controls it sinks onto the cart coasting beneath it and on to the ground, and the one stderr line
    # must say both with the times, not "released: True".
    path = tmp_path / "slow.toml"
    save_config(with_values(CatapultConfig(), {"launch.release": "speed", "launch.release_speed_mps": 12.0,
                                               "uav.pitch_hold_kp": 0.0, "uav.pitch_hold_kq_s": 0.0}), path)
    assert run_cli(["simulate", "--config", str(path), "--json"]) == 1
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["uav_outcome"] == "cart_contact"
    line = captured.err.strip().splitlines()[-1]
    assert re.fullmatch(r"catapult simulate: the UAV touches the cart at t = \d+\.\d{9} s: .*; "
                        r"the UAV hit the ground at t = \d+\.\d{4} s, [0-9.]+ m downrange, "
                        r"speed [0-9.]+ m/s", line), line


#: The documented type of each ``simulate --json`` key (the summary's docstring and README): a number where a
#: quantity exists in the run (``None`` where it does not, e.g. no release), names as strings, flags as bools.
SUMMARY_TYPES = {"min_gap_container": str, "contact": (dict, type(None)), "overrun": bool, "released": bool,
                 "outcome": str, "uav_outcome": (str, type(None)), "thrust_saturated": bool, "integrator": str,
                 "model": str}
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
    # The documented exit codes: a failure during the run (here the integrator's, as SimulationError) is exit 1 with
    # the failure's own message on stderr and in the JSON reply, never a traceback nor exit 2.
    from catapult.cli import simulate as simulate_cli
    from catapult.simulate import SimulationError

    def failing(*args: object, **kwargs: object) -> None:
        raise SimulationError("cvodes failed in the attached phase: CV_CONV_FAILURE", phase="attached",
                              time_s=0.5, states=())

    monkeypatch.setattr(simulate_cli, "simulate_launch", failing)
    assert run_cli(["simulate", "--json"]) == 1
    captured = capsys.readouterr()
    assert "CV_CONV_FAILURE" in captured.err and "Traceback" not in captured.err
    reply = json.loads(captured.out)
    assert reply["exit_code"] == 1 and "CV_CONV_FAILURE" in reply["error"]


@pytest.mark.slow
def test_two_processes_writing_the_same_output_folder_leave_one_whole_run(tmp_path: Path) -> None:
    # Two launches of different constant accelerations written to one --out at the same time: both commands
    # succeed and the folder holds one of the two runs whole, its CSV agreeing with its own summary (the
    # release time of a constant-acceleration launch from rest is sqrt(2 L / a), so the two runs differ).
    out = tmp_path / "shared"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    runs = []
    for acceleration in (14.7, 15.5):
        profile = ProfileTable("time_s", "acceleration_mps2", [0.0], [acceleration], meta={"written_by": "test"})
        path = profile.save(tmp_path / f"a{acceleration}.json")
        runs.append(subprocess.Popen([sys.executable, "-m", "catapult.cli", "simulate", "--profile", str(path),
                                      "--no-figures", "--out", str(out)], env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True))
    results = [(r.wait(timeout=300), r.stderr.read()) for r in runs]
    assert [code for code, _ in results] == [0, 0], results
    summary = json.loads((out / "summary.json").read_text())
    with (out / "attached.csv").open() as handle:
        last = list(csv.DictReader(handle))[-1]
    assert float(last["t_s"]) == pytest.approx(summary["release_time_s"], abs=1e-9)
    length = CatapultConfig().track.powered_length_m
    assert any(summary["release_time_s"] == pytest.approx(math.sqrt(2 * length / a), rel=1e-6) for a in (14.7, 15.5))
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no staging folder left


def test_a_folder_of_another_command_is_refused_before_the_launch(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    from catapult.cli import simulate as simulate_cli
    from catapult.cli.outputs import write_marker

    out = tmp_path / "o1"
    out.mkdir()
    (out / "profile.json").write_text("{}")
    write_marker(out, "catapult optimize", ["profile.json"])
    monkeypatch.setattr(simulate_cli, "simulate_launch", lambda *a, **k: pytest.fail("simulated before refusing"))
    assert run_cli(["simulate", "--out", str(out)]) == 2
    assert "holds a run of `catapult optimize`" in capsys.readouterr().err


@pytest.mark.slow  # two launches and the figures
def test_vibration_reports_the_ripple(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # --vibration: the JSON carries the summary plus a "vibration" object, which vibration.json repeats; the
    # gap dip is the uniform rail's smallest gap minus the rippled one (identity), and the smallest gap is the
    # launch's own summary's; the figure and both tables are written.
    config = tmp_path / "ripple.toml"
    save_config(with_values(CatapultConfig(), {"levitation.ripple_amplitude": 0.1, "levitation.joint_depth": 0.2}),
                config)
    out = tmp_path / "run"
    code = run_cli(["simulate", "--config", str(config), "--vibration", "--json", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    document = json.loads(captured.out)
    vibration = document.pop("vibration")
    assert tuple(document) == SUMMARY_KEYS
    assert json.loads((out / "vibration.json").read_text()) == vibration
    assert vibration["min_gap_m"] == document["min_gap_m"]
    assert vibration["gap_dip_m"] == pytest.approx(vibration["uniform_min_gap_m"] - vibration["min_gap_m"], rel=1e-12)
    assert {c["excitation"] for c in vibration["crossings"]} == {"magnet pitch", "joints"}
    assert (out / "ripple.png").read_bytes().startswith(PNG_SIGNATURE)
    header = (out / "gap_spectrum.csv").read_text().splitlines()[0]
    assert header == ("frequency_hz,amplitude_front_left_m,amplitude_front_right_m,amplitude_rear_left_m,"
                      "amplitude_rear_right_m")
    assert (out / "gap_deviation.csv").read_text().startswith("time_s,gap_deviation_front_left_m,")


def test_vibration_over_a_uniform_rail_exits_2_naming_the_field(capsys: pytest.CaptureFixture[str]) -> None:
    assert run_cli(["simulate", "--vibration", "--json"]) == 2
    reply = json.loads(capsys.readouterr().out)
    assert reply["exit_code"] == 2 and reply["field"] == "levitation.ripple_amplitude"
def test_controller_config_without_a_controller_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                                          ) -> None:
    assert run_cli(["simulate", "--json", "--controller-config", str(tmp_path / "n.toml")]) == 2
    assert "--controller-config" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("law", ["lqr", "mpc"])
def test_controller_flies_a_weaker_motor(law: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Reference: the open loop with 4 % less thrust than commanded misses the release speed by about 2 %
    # (point-mass energy balance: v^2 proportional to the motor's work, 0.02 * 15.3 = 0.3 m/s); the LQR designed
    # on the nominal model keeps it within 0.05 m/s (the MPC too, without a QP failure); control.csv holds one row
    # per sample, within the motor.
    plant = tmp_path / "plant.toml"
    save_config(with_values(CatapultConfig(), {"motor.force_factor": 0.96}), plant)
    nominal = tmp_path / "nominal.toml"
    save_config(CatapultConfig(), nominal)
    out = tmp_path / "run"
    assert run_cli(["simulate", "--json", "--no-figures", "--config", str(plant), "--controller", law,
                    "--controller-config", str(nominal), "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert abs(summary["release_speed_error_mps"]) < 0.05
    assert summary["controller_failures"] == 0 and summary["controller_deadline_misses"] >= 0
    assert 0 < summary["thrust_margin_used"] <= 1 and summary["controller_max_compute_s"] > 0
    with (out / "control.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) > 900 and max(abs(float(r["command_N"])) for r in rows) <= CatapultConfig().motor.max_force_N
