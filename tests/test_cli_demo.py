"""``catapult demo`` end to end, in a fresh process as ``make demo`` runs it (slow: ~8 s, it checks the
derivation, simulates and optimises; run by ``make test-slow`` and CI).

References: the demo's own inputs. The default launch is the paper's constant acceleration (section 8), so it
must release at ``sqrt(2 a L)``; the optimised profile is asked for the configured release speed, and the
variable-step simulation of that profile must reach it (to 1e-3 m/s, the optimiser's own integration error;
the same bound as ``OptimalLaunch.verify`` tests).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from catapult.model.parameters import CatapultConfig


@pytest.mark.slow
def test_demo_runs_end_to_end_and_writes_every_result(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-m", "catapult.cli", "demo", "--out", str(out)], capture_output=True,
                          text=True, env=env, timeout=900, check=False)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "Traceback" not in proc.stderr
    config = CatapultConfig()
    launch = json.loads((out / "launch" / "summary.json").read_text())
    assert launch["released"] and launch["outcome"] == "stopped"
    a, length = config.launch.acceleration_mps2, config.track.powered_length_m
    assert launch["release_speed_mps"] == pytest.approx(math.sqrt(2 * a * length), rel=1e-6)
    profile = json.loads((out / "optimal" / "profile.json").read_text())
    assert profile["format"] == "catapult-profile/1" and len(profile["knots"]) == len(profile["values"]) > 2
    optimum = json.loads((out / "optimal_launch" / "summary.json").read_text())
    assert optimum["released"] and optimum["outcome"] == "stopped"
    assert optimum["release_speed_mps"] == pytest.approx(config.launch.release_speed_mps, abs=1e-3)
    assert any(p.suffix == ".png" for p in (out / "optimal").iterdir())
    # The count it prints is of figures (each written as PNG and SVG), not of files.
    stems = {p.stem for p in (out / "optimal").iterdir() if p.suffix in (".png", ".svg")}
    assert f"and {len(stems)} figures (PNG/SVG) in" in proc.stdout


@pytest.mark.slow
def test_demo_on_a_stale_generated_folder_exits_1_and_says_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    # The artifacts the demo runs on must be those the derivation writes: when derive --check would call them
    # stale, every other step may succeed, and still the demo refuses (exit 1) and prints why.
    from catapult.cli import main
    from catapult.errors import ExitCode
    from derivation import export

    reason = "generated/cart_ode.casadi differs from the derivation (planted by this test)"
    monkeypatch.setattr(export, "check_generated", lambda *args, **kwargs: [reason])
    code = main(["demo", "--out", str(tmp_path / "demo")])
    out = capsys.readouterr().out
    assert code == ExitCode.REFUSED
    assert f"generated/ is STALE: {reason}" in out
    assert (tmp_path / "demo" / "optimal" / "profile.json").is_file()  # the other steps did run
