"""Studies with the motor flown open loop (the nominal thrust table) or by the LQR (catapult.studies.controlled)."""

from __future__ import annotations

from importlib.resources import files

import numpy as np
import pytest

from catapult.control import Reference
from catapult.model.parameters import combined_mass_properties
from catapult.studies import load_study, run_study
from catapult.studies.controlled import ControllerChoice, prepare_control
from catapult.studies.statistics import quantile_interval
from catapult.studies.uncertainty import UncertaintyError

STUDY = files("catapult") / "data" / "closed_loop_study.toml"


@pytest.mark.slow
def test_quantile_interval_covers_like_the_binomial() -> None:
    # Reference: the order-statistic interval of a quantile is distribution-free, with coverage at least 95 %
    # (Hahn and Meeker); on 300 samples of 400 uniform values the interval of the 0.9 quantile covers the true
    # value 0.9 in at least 95 % - 4 % of them (binomial: sd = sqrt(0.95 * 0.05 / 300) = 1.26 %, so 3.2 sd) and,
    # the ranks being integers, in at most 95 % + 4 %.
    rng = np.random.default_rng(0)
    covered = [lo <= 0.9 <= hi for lo, hi in (quantile_interval(rng.random(400), 0.9)[1:] for _ in range(300))]
    assert np.mean(covered) == pytest.approx(0.95, abs=0.04)
    q, low, hi = quantile_interval(np.arange(10.0), 0.99)
    assert q == pytest.approx(8.91) and low == 8.0 and hi == np.inf  # too few samples for a finite upper end


def test_an_unknown_controller_is_refused_naming_the_option() -> None:
    study = load_study(STUDY)
    with pytest.raises(UncertaintyError, match="--controller") as info:
        prepare_control("pid", study.config, None)
    assert info.value.field == "--controller"


def _energy_balance_error(study, rows) -> np.ndarray:
    """The open-loop release-speed error of each sample from the point-mass energy balance at the release
    position: ``1/2 (m + dm)(v + dv)^2 = W_F (1 + dk) + (T + dT) L - W_D (1 + dC)``, to first order
    ``dv = (dk W_F + dT L - dC W_D - dm v^2 / 2) / (m v)`` with the nominal launch's motor work ``W_F``, cart drag
    work ``W_D`` (``1/2 rho C_D A v^2`` along the rails) and UAV thrust ``T`` over the powered length ``L``."""
    config = study.config
    ref = Reference.of_launch(config)
    s, v = ref.position_m, ref.speed_mps
    work_motor = np.trapezoid(ref.thrust_N * config.motor.force_factor, s)
    work_drag = np.trapezoid(0.5 * config.environment.air_density_kgpm3 * config.cart.drag_area_m2 * v**2, s)
    mass, speed, length = combined_mass_properties(config).mass, ref.release_speed_mps, ref.release_position_m
    col = {name: np.array([float(r[name]) for r in rows]) for name in study.fields}
    dk = col["motor.force_factor"] / config.motor.force_factor - 1
    dT = col["launch.uav_thrust_N"] - config.launch.uav_thrust_N
    dC = col["cart.drag_area_m2"] / config.cart.drag_area_m2 - 1
    dm = col["uav.mass_kg"] - config.uav.mass_kg
    return (dk * work_motor + dT * length - dC * work_drag - dm * speed**2 / 2) / (mass * speed)


@pytest.mark.slow
def test_the_lqr_shrinks_the_open_loop_release_speed_error(tmp_path) -> None:
    # Reference: the open loop's error predicted by the point-mass energy balance of each sample's parameters
    # (_energy_balance_error, independent of the 6-DOF model and its integrator): the simulated open-loop errors
    # follow it (correlation > 0.98, rms within 15 %); the LQR on the same samples keeps every release within
    # 0.05 m/s and below a fifth of the open loop's largest predicted miss (the MPC too), with no failure at all
    # (the slow UAVs of the open loop may land back on the cart: uav_cart_contact) and no rail contact in either.
    study = load_study(STUDY)
    results = {c: run_study(study, samples=12, seed=5, out=tmp_path / c.value, workers=1, controller=c,
                            progress=None, figures=False) for c in ControllerChoice}
    rows = results[ControllerChoice.NONE].rows
    predicted = _energy_balance_error(study, rows)
    open_loop = np.array([r["release_speed_error_mps"] for r in rows])
    closed = np.array([r["release_speed_error_mps"] for r in results[ControllerChoice.LQR].rows])
    assert np.corrcoef(predicted, open_loop)[0, 1] > 0.98
    assert np.sqrt(np.mean(open_loop**2)) == pytest.approx(np.sqrt(np.mean(predicted**2)), rel=0.15)
    assert np.max(np.abs(closed)) < min(0.05, 0.2 * np.max(np.abs(predicted)))
    assert results[ControllerChoice.LQR].statistics["failure"]["any"]["count"] == 0
    for result in results.values():
        assert all(r["outcome"] == "stopped" for r in result.rows)
    stats = results[ControllerChoice.LQR].statistics["release_speed_error"]
    assert stats["within_tolerance"] == 12 and stats["abs_quantile_0.99_mps"] < 0.05
    # The MPC on the same samples: every release within the tolerance, no QP failure, its cost reported.
    mpc = np.array([r["release_speed_error_mps"] for r in results[ControllerChoice.MPC].rows])
    assert np.max(np.abs(mpc)) < min(0.05, 0.2 * np.max(np.abs(predicted)))
    cost = results[ControllerChoice.MPC].statistics["release_speed_error"]["controller"]
    assert cost["failures"] == 0 and cost["max_compute_s"] > 0
    assert results[ControllerChoice.NONE].statistics["release_speed_error"]["controller"] is None
