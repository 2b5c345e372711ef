"""Parametric re-solves: one NLP, warm starts, a monotone trade-off, unreachable points recorded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from catapult.optimal_control import ProblemError, parse_sweep_spec, reachable_speed_bound, sweep
from catapult.optimal_control.sweep import INFEASIBLE_TARGET
from catapult.parameters import CatapultConfig


@pytest.fixture(scope="module")
def result():
    config = CatapultConfig()
    speeds = [12.0, 14.0, 16.0, 18.0, reachable_speed_bound(config) + 0.5]
    return sweep(config, target_speeds=speeds, powered_lengths=[config.track.powered_length_m], N=20)


def test_peak_acceleration_rises_with_the_target(result) -> None:
    solved = [p for p in result.points if p.success]
    assert len(solved) == 4
    peaks = np.array([p.peak_accel_mps2 for p in solved])
    # Independent ordering: a higher release speed over the same track needs more acceleration, and each peak
    # is at least the point-mass minimum v^2 / (2 L) (to the 1e-3 the pitch dynamics and the ramp allow).
    assert np.all(np.diff(peaks) > 0)
    for p in solved:
        assert p.peak_accel_mps2 >= p.target_speed_mps**2 / (2 * p.powered_length_m) * (1 - 1e-3)


def test_sweep_reuses_the_nlp_with_warm_starts(result) -> None:
    solved = [p for p in result.points if p.success]
    assert not solved[0].warm_start and all(p.warm_start for p in solved[1:])
    # Warm starts from the neighbouring solution need fewer iterations than the cold first solve.
    assert max(p.iterations for p in solved[1:]) < solved[0].iterations
    assert result.setup_time_s > 0 and result.solve_time_s == pytest.approx(sum(p.solve_time_s for p in result.points))


def test_unreachable_target_is_recorded_not_raised(result) -> None:
    last = result.points[-1]
    assert last.status == INFEASIBLE_TARGET and not last.success and math.isnan(last.peak_accel_g)
    assert last.target_speed_mps > last.reachable_bound_mps
    table = result.table()
    assert "unreachable" in table and "peak along-track acceleration [g]" in table
    assert f"{result.points[0].peak_accel_g:.3f}" in table


def test_parse_sweep_spec() -> None:
    spec = parse_sweep_spec("target_speed=12:24:13,powered_length=6:10:3")
    assert spec["target_speeds"] == pytest.approx(tuple(np.linspace(12, 24, 13)))
    assert spec["powered_lengths"] == pytest.approx((6.0, 8.0, 10.0))
    assert parse_sweep_spec("target_speed=15") == {"target_speeds": (15.0,)}
    for bad in ("speed=12:24:13", "target_speed=12:24", "target_speed=12:24:x", "target_speed=-1",
                "target_speed=12:24:0"):
        with pytest.raises(ProblemError, match="--sweep item"):
            parse_sweep_spec(bad)
