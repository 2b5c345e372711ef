"""Separation of the UAV from the cart after the release (:mod:`catapult.simulate.separation`).

References: the clearance of the documented outlines worked out by hand for bodies placed at known positions
and angles (heights, Pythagoras beyond the deck's edge, the rotation of a pitched keel), the invariance of a
relative clearance under the base rotation, and the launch itself: a UAV carried too low touches the braking
cart, a physics failure (exit 1) reported with the time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from catapult.cli import main
from catapult.model.parameters import CatapultConfig, save_config, with_values
from catapult.simulate import simulate_launch
from catapult.simulate.separation import _far_bound, clearance, separation

CONFIG = CatapultConfig()


def _state(x: float = 0.0, y: float = 0.0, z: float = 0.0, phi: float = 0.0, theta: float = 0.0,
           psi: float = 0.0) -> np.ndarray:
    s = np.zeros(12)
    s[:6] = x, y, z, phi, theta, psi
    return s


def test_clearance_over_the_deck_is_the_height_of_the_keel() -> None:
    # Level bodies, the UAV's centre of mass 0.10 m above the cart's (z down): its keel line is
    # uav.underside_z_m = 0.03 m below that, the deck at z_s = -0.04, so 0.10 - 0.03 - 0.04 = 0.03 m.
    value = clearance(CONFIG, _state(), _state(z=-0.10))
    assert float(value[0]) == pytest.approx(0.03, abs=1e-15)
    # Pitched nose up by 10 deg about its centre of mass, the rear end (x_c = -0.30) is the lowest:
    # z = 0.10 - (0.30 sin 10 deg + 0.03 cos 10 deg) above the cart's centre, minus the deck's 0.04.
    th = math.radians(10.0)
    expected = 0.10 - (0.30 * math.sin(th) + 0.03 * math.cos(th)) - 0.04
    assert float(clearance(CONFIG, _state(), _state(z=-0.10, theta=th))[0]) == pytest.approx(expected, abs=1e-15)


def test_clearance_beyond_the_deck_is_the_distance_to_its_edge() -> None:
    # The UAV 1 m ahead and 0.2 m to the side, its keel 0.01 m above the deck plane: the nearest keel point is
    # its rear end, (1 - 0.30) - 0.30 = 0.40 m ahead of the deck's front edge and 0.2 - 0.125 = 0.075 m beside
    # it, so the clearance is the Pythagorean distance.
    value = float(clearance(CONFIG, _state(), _state(x=1.0, y=0.2, z=-0.08))[0])
    assert value == pytest.approx(math.sqrt(0.40**2 + 0.075**2 + 0.01**2), abs=1e-15)
    # Below the deck plane but beside the deck: the horizontal distance only.
    value = float(clearance(CONFIG, _state(), _state(x=0.0, y=0.5, z=0.05))[0])
    assert value == pytest.approx(0.5 - 0.125, abs=1e-15)


def test_clearance_is_relative_and_invariant_under_the_base_rotation() -> None:
    # The same relative placement on a 15 deg, 5 deg banked base: positions in f rotated by R_m/f^T, angles
    # (relative to m) unchanged. Reference: the level-base value.
    rng = np.random.default_rng(3)
    inclined = with_values(CONFIG, {"track.base_inclination_rad": math.radians(15.0),
                                    "track.base_bank_rad": math.radians(5.0)})
    th, ph = math.radians(15.0), math.radians(5.0)
    r_mf = np.array([[math.cos(th), 0.0, -math.sin(th)],
                     [math.sin(ph) * math.sin(th), math.cos(ph), math.sin(ph) * math.cos(th)],
                     [math.cos(ph) * math.sin(th), -math.sin(ph), math.cos(ph) * math.cos(th)]])
    for _ in range(20):
        cart = _state(*rng.uniform(-0.2, 0.2, 3), *rng.uniform(-0.1, 0.1, 3))
        uav = _state(*(cart[:3] + rng.uniform([-0.5, -0.2, -0.2], [0.5, 0.2, -0.05])), *rng.uniform(-0.3, 0.3, 3))
        level = float(clearance(CONFIG, cart, uav)[0])
        cart_f, uav_f = cart.copy(), uav.copy()
        cart_f[:3], uav_f[:3] = r_mf.T @ cart[:3], r_mf.T @ uav[:3]
        assert float(clearance(inclined, cart_f, uav_f)[0]) == pytest.approx(level, abs=1e-14)


def test_first_touch_is_located_between_samples() -> None:
    # A UAV sinking at 1 m/s from 0.03 m of clearance, sampled every 10 ms: it touches at t = 0.03 s exactly.
    t = np.linspace(0.0, 0.1, 11)
    cart = np.tile(_state(), (t.size, 1))
    uav = np.array([_state(z=-0.10 + ti) for ti in t])
    result = separation(CONFIG, t, cart, t, uav)
    assert result.touched
    assert result.contact_time_s == pytest.approx(0.03, abs=2e-9)
    assert result.min_clearance_m == pytest.approx(0.03 - 0.1, abs=1e-12)
    assert "touches the cart at t = 0.0300000" in result.report()


def test_default_launch_clears_the_cart() -> None:
    # uav.underside_z_m's source: "the keel clears the braking cart by ~6 mm after the default release (the
    # pitch hold rotates the nose up, the tail down; ~15 mm with neutral controls)".
    result = simulate_launch(CONFIG)
    assert result.separation is not None and not result.separation.touched
    assert result.summary["min_clearance_m"] == pytest.approx(0.006, abs=0.001)
    assert result.summary["uav_outcome"] == "flying" and result.exit_code == 0
    neutral = simulate_launch(with_values(CONFIG, {"uav.pitch_hold_kp": 0.0, "uav.pitch_hold_kq_s": 0.0}))
    assert neutral.summary["min_clearance_m"] == pytest.approx(0.015, abs=0.001)


def test_a_uav_carried_too_low_touches_the_braking_cart(tmp_path, capsys) -> None:
    # Keel 5 mm above the deck at the release: the cart, unloaded, rises and pitches while the UAV sinks, so
    # they touch within the first tenth of a second: exit 1, with the time on stderr.
    config = with_values(CONFIG, {"uav.underside_z_m": 0.055})
    result = simulate_launch(config)
    sep = result.separation
    assert sep is not None and sep.touched
    release = result.release.time_s
    assert release < sep.contact_time_s < release + 0.1
    assert sep.min_clearance_m < 0.0
    assert result.summary["uav_outcome"] == "cart_contact" and result.exit_code == 1
    path = tmp_path / "low.toml"
    save_config(config, path)
    assert main(["simulate", "--config", str(path), "--no-figures", "--out", str(tmp_path / "out")]) == 1
    assert "touches the cart at t = " in capsys.readouterr().err


def test_a_keel_that_starts_in_the_deck_touches_at_the_release() -> None:
    # The keel line 0.10 - 0.07 = 0.03 m above the cart's centre of mass, below its deck at 0.04 m (z_s down):
    # the outlines overlap from the first sample, so the touch is the release itself (1 cm deep).
    config = with_values(CONFIG, {"uav.underside_z_m": 0.07})
    result = simulate_launch(config)
    sep = result.separation
    assert sep is not None and sep.touched
    assert sep.contact_time_s == result.release.time_s
    assert result.summary["uav_outcome"] == "cart_contact" and result.exit_code == 1


def test_separation_skips_only_samples_that_cannot_be_the_closest() -> None:
    """Reference: the clearance at every sample (:func:`clearance`); :func:`separation` evaluates it only
    where the keel lies over the deck lengthwise or its lower bounds (from the centres of mass, then from the
    keel's end points) are below the smallest value found, so its minimum, the time of the minimum and the
    first touch must be those of the full evaluation; the centres-of-mass bound is never above the clearance."""
    rng = np.random.default_rng(4)
    n = 400
    t = np.linspace(0.0, 0.4, n)
    for case in range(20):
        cart = rng.standard_normal((n, 12)) * 0.02
        uav = rng.standard_normal((n, 12)) * 0.02
        uav[:, 0] += np.linspace(-0.5, 3.0, n) * rng.uniform(0.2, 1.5)  # the UAV pulls ahead of the cart
        uav[:, 2] -= rng.uniform(0.04, 0.2)  # and above it (z down), sometimes low enough to touch
        if case % 2:  # low once ahead of the deck: the closest sample may lie beyond the deck's edge
            uav[:, 2] += np.where(uav[:, 0] > 0.62, 0.15, 0.0)
        if case % 5 == 0:  # pitched and yawed bodies: the far bound must hold for any attitude
            cart[:, 3:6] *= 15.0
            uav[:, 3:6] *= 15.0
        full = clearance(CONFIG, cart, uav)
        assert np.all(_far_bound(CONFIG, cart, uav) <= np.maximum(full, 0.0)), case
        result = separation(CONFIG, t, cart, t, uav)
        k = int(np.argmin(full))
        assert result.min_clearance_m == full[k], case
        assert result.min_time_s == t[k], case
        assert result.touched == bool(np.any(full <= 0.0)), case


def test_a_non_finite_sample_is_refused_with_its_index() -> None:
    t = np.linspace(0.0, 0.1, 5)
    cart, uav = np.zeros((5, 12)), np.zeros((5, 12))
    uav[:, 2] = -0.3
    uav[3, 4] = np.nan
    with pytest.raises(ValueError, match=r"uav_x: 1 non-finite sample\(s\), the first at index 3"):
        separation(CONFIG, t, cart, t, uav)
