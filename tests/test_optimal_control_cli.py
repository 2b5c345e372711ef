"""``catapult optimize`` (catapult.cli.optimize): outputs, the one JSON object, exit codes 0, 1, 2."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import pytest

from catapult.cli.optimize import main
from catapult.errors import ExitCode
from catapult.model.profiles import load_profile
from catapult.optimal_control import stoppable_speed_bound

KEYS = ("status", "objective", "release_speed_mps", "release_time_s", "release_position_m", "peak_accel_mps2",
        "min_gap_m", "setup_time_s", "solve_time_s", "iterations")


RADAU_8 = ["-N", "8", "--transcription", "radau"]  # small and quick: Radau is A-stable at any N


def _json(capfd: pytest.CaptureFixture[str]) -> tuple[dict, str]:
    out, err = capfd.readouterr()
    return json.loads(out), err  # the whole of stdout is one JSON object


@pytest.mark.slow
def test_optimize_json_writes_profile_figures_and_verification(tmp_path: Path, capfd) -> None:
    code = main(["-N", "12", "--transcription", "radau", "--json", "--out", str(tmp_path)])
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


@pytest.mark.slow
def test_fatrop_keeps_stdout_to_the_json(tmp_path: Path, capfd) -> None:
    code = main([*RADAU_8, "--solver", "fatrop", "--json", "--no-figures", "--no-verify", "--out", str(tmp_path)])
    reply, _ = _json(capfd)
    assert code == ExitCode.OK and reply["solver"].startswith("fatrop")


def test_unreachable_target_exits_1_with_both_numbers(tmp_path: Path, capfd) -> None:
    code = main(["--target-speed", "100", "--json", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.REFUSED
    assert reply["exit_code"] == ExitCode.REFUSED and reply["target_speed_mps"] == 100.0
    assert reply["bound_mps"] == pytest.approx(stoppable_speed_bound())  # the default launch brakes
    assert "100" in err and f"{reply['bound_mps']:.6g}" in err


@pytest.mark.slow
def test_solver_failure_exits_1(tmp_path: Path, capfd) -> None:
    # 23 m/s is under the point-mass bound of the 8 m track (28.4 m/s, from the force and power limits alone),
    # so it is not refused before solving, but above what the 6-DOF launch reaches: IPOPT proves it infeasible.
    code = main([*RADAU_8, "--target-speed", "23", "--json", "--no-figures", "--out", str(tmp_path)])
    reply, _ = _json(capfd)
    assert code == ExitCode.REFUSED and reply["status"] == "Infeasible_Problem_Detected"
    assert "solver failed" in reply["error"]


def test_gap_bounds_the_rest_state_violates_exit_2_naming_the_flag(tmp_path: Path, capfd) -> None:
    # A smallest gap above the rest gap of ~10 mm: no launch can start with every container that high.
    code = main(["--min-gap-m", "0.02", "--json", "--no-figures", "--out", str(tmp_path)])
    reply, _ = _json(capfd)
    assert code == ExitCode.BAD_INPUT and reply["field"] == "--min-gap-m"
    assert reply["error"].startswith("--min-gap-m: min_gap_m = 0.02: the cart rests on gaps down to")


@pytest.mark.parametrize(("argv", "named"), [
    (["-N", "1"], "argument -N: 1: expected an integer number of intervals >= 2"),
    (["--objective", "speed"], "--objective: objective term 'speed': expected one of"),
    (["--target-speed", "-3"], "argument --target-speed: -3: expected a release speed in m/s > 0"),
    (["--config", "/nonexistent/config.toml"], "/nonexistent/config.toml: cannot read configuration"),
    (["--sweep", "speed=1:2:3"], "--sweep item 'speed=1:2:3': expected"),
    (["--min-gap-m", "0.04"], "--min-gap-m 0.04: expected a gap below --max-gap-m = 0.03 m (its default)"),
    (["--min-gap-m", "-0.01"], "argument --min-gap-m: -0.01: expected a gap in metres >= 0"),
    (["--sweep", ""], "--sweep '': expected NAME=START:STOP:COUNT"),
    (["--sweep", "target_speed=12:14:2,target_speed=15"], "names target_speed twice"),
    (["--objective", "energy=0"], "--objective: objective = {energy=0}: expected at least one weight > 0"),
    (["--objective", "energy,energy=2"], "names energy twice"),
    (["--degree", "12"], "argument --degree: 12: expected an integer collocation degree <= 9"),
    (["--refine"], "--refine 4: refines until the verified bounds hold; expected it together with --verified-bounds"),
    (["--refine", "2", "--no-verify"], "--refine 2: refines until the verified bounds hold; expected it together"),
    (["--verified-bounds", "--no-verify"], "--verified-bounds: checks the bounds by simulating the optimum; expected "
                                           "it without --no-verify"),
    (["--verified-bounds", "--refine", "--no-verify"], "--refine: checks the bounds by simulating the optimum"),
    (["--verified-bounds", "--sweep", "target_speed=12:14:2"], "--verified-bounds: verifies a single optimisation"),
    (["--verified-bounds", "--refine", "0"], "argument --refine: 0: expected an integer number of rounds >= 1"),
])
def test_bad_input_exits_2_naming_the_field(argv: list[str], named: str, tmp_path: Path, capfd) -> None:
    code = main([*argv, "--json", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.BAD_INPUT and reply["exit_code"] == ExitCode.BAD_INPUT
    assert named in reply["error"] and named in err
    assert "<Objective" not in err  # no Python repr
    assert len(err.splitlines()) == 1  # one line, before any work


def test_bad_option_exits_2(capfd) -> None:
    assert main(["--solver", "snopt"]) == ExitCode.BAD_INPUT
    assert "invalid choice" in capfd.readouterr().err


@pytest.mark.slow  # about 3 s: a CLI sweep of three solves
def test_sweep_prints_the_table(tmp_path: Path, capfd) -> None:
    code = main(["--sweep", "target_speed=12:14:2,powered_length=8", "-N", "10", "--transcription", "radau",
                 "--no-figures",
                 "--out", str(tmp_path)])
    out, _ = capfd.readouterr()
    assert code == ExitCode.OK
    assert "peak along-track acceleration [g]" in out and "L = 8 m" in out
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert [p["target_speed_mps"] for p in data["points"]] == [12.0, 14.0]
    assert all(p["success"] for p in data["points"])
    assert data["points"][0]["peak_accel_g"] < data["points"][1]["peak_accel_g"]


@pytest.mark.slow  # a CLI process that builds the problem (1.1 s)
def test_huge_n_is_refused_with_a_size_estimate(tmp_path: Path, capfd) -> None:
    from catapult.optimal_control.nlp import LaunchNLP
    from catapult.optimal_control.problem import LaunchProblem
    from catapult.optimal_control.transcription import MultipleShooting

    code = main(["-N", "1000000000", "--json", "--out", str(tmp_path)])
    reply, _err = _json(capfd)
    assert code == ExitCode.BAD_INPUT and reply["field"] == "-N"
    assert reply["error"].startswith("-N 1000000000: expected at most 2000 intervals")
    # The estimate scales the size of the default transcription (RK4 multiple shooting, the SQP's stage-wise layout)
    # at N = 100, built here independently.
    per_interval = LaunchNLP(LaunchProblem(), MultipleShooting(N=100), assembled=True).n_w / 100
    assert f"about {per_interval * 1e9:.2g} decision variables" in reply["error"]
    assert " GB of memory" in reply["error"]
    assert list(tmp_path.iterdir()) == []


def test_unreachable_target_names_the_flag(tmp_path: Path, capfd) -> None:
    code = main(["--target-speed", "500", "--json", "--out", str(tmp_path)])
    reply, _err = _json(capfd)
    assert code == ExitCode.REFUSED
    assert reply["error"].startswith("--target-speed = 500 m/s is above the reachable release speed")
    assert "lower --target-speed" in reply["error"] and "launch.release_speed_mps" not in reply["error"]


@pytest.mark.parametrize("extra", [[], ["--sweep", "target_speed=12:14:2"]])
def test_unusable_out_is_refused_before_solving(extra: list[str], tmp_path: Path, monkeypatch, capfd) -> None:
    optimizer = importlib.import_module("catapult.optimal_control.optimizer")
    sweep = importlib.import_module("catapult.optimal_control.sweep")  # the package's `sweep` is the function

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("the NLP was built before --out was checked")

    monkeypatch.setattr(optimizer, "LaunchOptimizer", never)
    monkeypatch.setattr(sweep, "LaunchOptimizer", never)
    target = tmp_path / "file.json"
    target.write_text("{}")
    code = main([*extra, "--json", "--out", str(target)])
    reply, err = _json(capfd)
    assert code == ExitCode.BAD_INPUT and reply["field"] == "--out"
    assert err == f"catapult optimize: --out {target} is a file: expected a folder\n"


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_sweep_with_an_unreachable_point_exits_0_and_says_why(tmp_path: Path, capfd) -> None:
    bound = stoppable_speed_bound()  # the analytic force/power/brake bound of the default catapult on 8 + 4 m
    code = main(["--sweep", f"target_speed=14:{bound + 5:.2f}:2,powered_length=8", "-N", "10",
                 "--transcription", "radau", "--no-figures",
                 "--json", "--progress", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.OK  # every reachable point solved
    assert [p["success"] for p in reply["points"]] == [True, False]
    assert reply["points"][0]["why_not_solved"] is None
    assert reply["points"][1]["why_not_solved"].startswith("unreachable: above the release speed bound")
    table = (tmp_path / "sweep.txt").read_text()
    assert f"L = 8 m, {bound + 5:.2f} m/s: unreachable: above the release speed bound {bound:.4g} m/s" in table
    assert "1 of 2 sweep points above the release speed bound of their length, unreachable" in err
    assert "sweep points not solved" not in err
    assert "sweep point 1/2: L = 8 m, 14 m/s: Solve_Succeeded" in err  # --progress under --json
    assert "sweep point 2/2" in err


@pytest.mark.slow  # about 0.6 s: the NLP's build
def test_a_sweep_with_no_reachable_point_exits_1(tmp_path: Path, capfd) -> None:
    # Every target above the analytic bound of the default catapult: nothing is optimised, which is the single
    # unreachable target's exit 1, not a success.
    bound = stoppable_speed_bound()
    code = main(["--sweep", f"target_speed={bound + 1:.2f}:{bound + 3:.2f}:2", "-N", "10", "--transcription", "radau",
                 "--no-figures", "--json", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.REFUSED
    assert [p["success"] for p in reply["points"]] == [False, False]
    assert "2 of 2 sweep points above the release speed bound" in err and "no sweep point was solved" in err


@pytest.mark.slow  # about 1 s: two solves
def test_sweep_with_a_point_over_budget_exits_1_and_says_why(tmp_path: Path, capfd, monkeypatch) -> None:
    # A budget of one iteration (every other point's least budget and factor forced down) cannot solve 16 m/s from
    # 14 m/s's solution (IPOPT takes tens of iterations here): that point is below the bound and unsolved.
    sweep = importlib.import_module("catapult.optimal_control.sweep")
    monkeypatch.setattr(sweep, "BUDGET_FACTOR", 0)
    monkeypatch.setattr(sweep, "BUDGET_MIN_ITERATIONS", {choice: 1 for choice in sweep.BUDGET_MIN_ITERATIONS})
    code = main(["--sweep", "target_speed=14:16:2", "-N", "10", "--transcription", "radau", "--no-figures",
                 "--json", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.REFUSED
    assert [p["status"] for p in reply["points"]][1] == "iteration_budget"
    assert "1 of 2 sweep points not solved (the table says why)" in err


@pytest.mark.slow  # about 10 s: the README's own sweep, 11 points at N = 100
def test_the_readme_sweep_exits_0_with_every_point_solved(tmp_path: Path, capfd) -> None:
    # The usage block of README.md shows a sweep; every point of it is below the stoppable bound and reachable
    # (solved), so the command must succeed.
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    (line,) = [text for text in readme.splitlines() if text.startswith(".venv/bin/catapult optimize --sweep")]
    args = line.split("#")[0].split()[2:]
    code = main([*args, "--no-figures", "--json", "--out", str(tmp_path)])
    reply, _ = _json(capfd)
    assert code == ExitCode.OK
    assert reply["points"] and all(p["success"] for p in reply["points"])


def test_json_is_silent_on_progress_unless_asked(tmp_path: Path, capfd) -> None:
    code = main([*RADAU_8, "--json", "--no-figures", "--no-verify", "--out", str(tmp_path)])
    _, err = _json(capfd)
    assert code == ExitCode.OK
    assert "building the NLP" not in err and "solving with" not in err and "IPOPT iteration" not in err


def test_json_without_out_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capfd) -> None:
    # Issue 21, item 5: like `simulate --json`, `optimize --json` writes nothing unless --out names a folder
    # (it wrote out/optimize/ into the working folder).
    monkeypatch.chdir(tmp_path)
    code = main([*RADAU_8, "--json", "--no-figures", "--no-verify"])
    reply, _ = _json(capfd)
    assert code == ExitCode.OK and reply["status"] == "Solve_Succeeded"
    assert reply["files"] == [] and list(tmp_path.iterdir()) == []


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_a_solve_reports_its_iterations_while_it_runs(tmp_path: Path, capfd) -> None:
    # Progress of a long solve: IPOPT's iteration callback reports the iteration and objective (the first one
    # always, then at most once a second), before the final status line.
    import re

    code = main([*RADAU_8, "--json", "--progress", "--no-figures", "--no-verify", "--out", str(tmp_path)])
    reply, err = _json(capfd)
    assert code == ExitCode.OK
    iterations = [int(m) for m in re.findall(r"IPOPT iteration (\d+): objective [-+0-9.e]+", err)]
    # IPOPT calls back once before its first iteration (iteration 0) and after each one.
    assert iterations and iterations[0] == 0 and iterations == sorted(iterations)
    assert iterations[-1] <= reply["iterations"]  # counted from the start of this solve
    assert err.index("IPOPT iteration") < err.index("Solve_Succeeded after")


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_human_output_has_units_and_no_none(tmp_path: Path, capfd) -> None:
    import re

    code = main([*RADAU_8, "--no-figures", "--out", str(tmp_path)])
    out, err = capfd.readouterr()
    assert code == ExitCode.OK
    assert "building the NLP" in err and "solving with" in err  # progress on stderr by default
    assert "None" not in out
    for number in re.findall(r"\d+\.\d+", out.split("\nwrote ")[0]):
        assert len(number.replace(".", "").lstrip("0")) <= 6, number
    assert re.search(r"^release_speed_mps +15 m/s$", out, re.M)
    assert re.search(r"^energy_J +[0-9.]+ J$", out, re.M)


# -- verified bounds (issue 20, item 4) -------------------------------------------------------------------------

_COARSE = ["-N", "20", "--transcription", "radau", "--min-gap-m", "0.008", "--json", "--no-figures"]


@pytest.mark.slow  # a solve and a simulation at N = 20
@pytest.mark.parametrize("flag", [[], ["--verified-bounds"]])
def test_a_violated_bound_is_reported_and_refused_only_when_asked(flag: list[str], capfd) -> None:
    # The case: the optimum holds 8 mm at its collocation points, the simulation dips to 7.93 mm between
    # them (0.9 % beyond, the tolerance is 0.05 %; the same case through the API in
    # tests/test_optimal_control_verified.py computes the dip from the simulated trajectories).
    code = main([*_COARSE, *flag])
    reply, err = _json(capfd)
    assert reply["verified"] is False
    violations = reply["verification"]["violations"]
    gap = next(v for v in violations if v["kind"] == "gap")
    assert (gap["side"], gap["phase"], gap["bound"], gap["unit"]) == ("lower", "powered", 0.008, "m")
    assert gap["value"] == pytest.approx(reply["verification"]["min_gap_m"], rel=1e-12)  # the smallest gap
    assert gap["relative"] == pytest.approx((0.008 - gap["value"]) / 0.008, rel=1e-9)
    assert gap["relative"] > reply["verification"]["tolerance"] == 5e-4
    lines = [line for line in err.splitlines() if "verified bound violated" in line]
    if flag:
        assert code == ExitCode.REFUSED
        assert len(lines) == len(violations)  # one line per violated bound
        assert lines[0].startswith("catapult optimize: verified bound violated: gap 7.93")
        assert "mm below its lower bound 8 mm at t = " in lines[0] and "(powered phase)" in lines[0]
        assert "% beyond (tolerance 0.05 %)" in lines[0]
    else:
        assert code == ExitCode.OK and lines == []


@pytest.mark.slow  # two solves and two simulations at N = 20
def test_refine_re_solves_until_the_bounds_hold_and_says_what_it_did(capfd) -> None:
    code = main([*_COARSE, "--verified-bounds", "--refine", "--progress"])
    reply, err = _json(capfd)
    assert code == ExitCode.OK and reply["verified"] is True
    assert reply["verification"]["violations"] == []
    assert reply["verification"]["min_gap_m"] >= 0.008 * (1 - 5e-4)  # the final simulation's smallest gap
    first = reply["refinement"][0]
    assert first["action"] == "tighten" and first["changes"]["min_gap_m"]["from"] == 0.008
    assert first["changes"]["min_gap_m"]["to"] > 0.008
    assert any(v["kind"] == "gap" for v in first["violated"])
    assert "refinement round 1: violated gap 7.93" in err  # the round on stderr (progress)
    assert "tighten min_gap_m 0.008 -> " in err


def test_an_rk4_mesh_too_coarse_exits_2_naming_the_flag(tmp_path: Path, capfd) -> None:
    # RK4 at N = 10 on the default launch: steps of about 0.107 s against the pitch mode's 44 rad/s, beyond RK4's
    # stability limit (catapult.optimal_control.stability; the limit itself is tested in
    # tests/test_optimal_control_stability.py). Refused before the NLP is built, naming -N and the N that works.
    code = main(["-N", "10", "--json", "--no-figures", "--out", str(tmp_path / "run")])
    reply, _ = _json(capfd)
    assert code == ExitCode.BAD_INPUT and reply["field"] == "-N"
    assert reply["error"].startswith("-N: N = 10: an RK4 step of the powered phase") and "use N >= 19" in reply["error"]
