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


def test_a_pitched_uav_clears_the_deck_by_its_tail() -> None:
    # Pitched nose up 20 deg, 0.5 m ahead of the cart's centre and 0.35 m above it: the elevator's trailing
    # edge (x_c, z_c) = (-0.81, -0.03) lies over the deck at x_s = 0.5 - 0.81 cos th - 0.03 sin th = -0.27 m,
    # 0.81 sin th - 0.03 cos th below the UAV's centre of mass, the lowest outline point (the keel's rear end
    # is 0.30 sin th + 0.03 cos th = 0.13 m below it); the deck is at z_s = -0.04.
    th = math.radians(20.0)
    value = float(clearance(CONFIG, _state(), _state(x=0.5, z=-0.35, theta=th))[0])
    assert value == pytest.approx(0.35 - (0.81 * math.sin(th) - 0.03 * math.cos(th)) - 0.04, abs=1e-15)
    # Without the tail (the boom lifted out of reach), the keel's rear end is the lowest: the outline is the
    # smaller of the two.
    keel_only = with_values(CONFIG, {"uav.tail_z_m": -5.0})
    value = float(clearance(keel_only, _state(), _state(x=0.5, z=-0.35, theta=th))[0])
    assert value == pytest.approx(0.35 - (0.30 * math.sin(th) + 0.03 * math.cos(th)) - 0.04, abs=1e-15)


def test_clearance_beyond_the_deck_is_the_distance_to_its_edge() -> None:
    # The UAV 1.5 m ahead and 0.2 m to the side, its keel 0.01 m and its tail boom (uav.tail_z_m = -0.03)
    # 0.07 m above the deck plane: the nearest outline point is the elevator's trailing edge, (1.5 - 0.81) -
    # 0.30 = 0.39 m ahead of the deck's front edge and 0.2 - 0.125 = 0.075 m beside it (the keel's rear end is
    # 0.90 m ahead), so the clearance is the Pythagorean distance.
    value = float(clearance(CONFIG, _state(), _state(x=1.5, y=0.2, z=-0.08))[0])
    assert value == pytest.approx(math.sqrt(0.39**2 + 0.075**2 + 0.07**2), abs=1e-15)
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


def _planar_clearance(config: CatapultConfig, result, x_c: np.ndarray, z_c: float) -> np.ndarray:
    """Reference: the clearance of the UAV's points ``(x_c, z_c)`` (axes c) from the cart's deck at every UAV
    sample, from the result's trajectories, written out for a launch in the vertical plane on a level base (no
    roll, yaw or sideslip): a point of a body pitched by theta is at (x cos th + z sin th, -x sin th + z cos th)
    from its centre of mass in f (z down); the cart's state is interpolated linearly between its samples and
    held after it stops, as the trajectories are defined. Over the deck lengthwise the clearance is the
    point's height above the deck plane; beyond its end, the distance to that edge (Pythagoras)."""
    uav, t = result.uav.x, result.uav.t
    cart = np.column_stack([np.interp(t, result.cart.t, result.cart.x[:, k]) for k in (0, 2, 4)])
    th_u, th_c = uav[:, 4:5], cart[:, 2:3]
    px = uav[:, 0:1] + x_c * np.cos(th_u) + z_c * np.sin(th_u) - cart[:, 0:1]
    pz = uav[:, 2:3] - x_c * np.sin(th_u) + z_c * np.cos(th_u) - cart[:, 1:2]
    x_s, z_s = px * np.cos(th_c) - pz * np.sin(th_c), px * np.sin(th_c) + pz * np.cos(th_c)
    beyond = np.maximum(np.abs(x_s) - config.cart.deck_half_length_m, 0.0)
    above = config.cart.deck_z_m - z_s
    return np.where(beyond == 0.0, above, np.hypot(beyond, np.maximum(above, 0.0))).min(axis=1)


def test_default_launch_clearance_is_the_smaller_of_keel_and_tail() -> None:
    # The reported clearance is the smallest over the outline: the keel line and the tail boom's underside,
    # each recomputed here by hand (_planar_clearance) at ~1 mm spacing from the launch's trajectories. Their
    # closest approaches are over the deck, where a straight segment's lowest point is one of its ends, which
    # both the outline and the reference sample, so they agree to rounding (1e-12 m). uav.underside_z_m's
    # source: "the keel clears the braking cart by ~6 mm after the default release"; uav.tail_z_m's: "The tail
    # clears the braking cart by ~25 mm after the default release; at the centre of mass's height it would
    # touch it".
    assert "~25 mm" in CONFIG.uav.__dataclass_fields__["tail_z_m"].metadata["source"]
    result = simulate_launch(CONFIG)
    assert np.max(np.abs(result.uav.x[:, [1, 3, 5]])) < 1e-12 and CONFIG.track.base_inclination_rad == 0.0

    def keel_and_tail(config: CatapultConfig, run) -> tuple[float, float]:
        u = config.uav
        keel = _planar_clearance(config, run, np.linspace(u.underside_rear_x_m, u.underside_front_x_m, 551),
                                 u.underside_z_m)
        tail = _planar_clearance(config, run, np.linspace(u.tail_rear_x_m, u.underside_rear_x_m, 511), u.tail_z_m)
        return float(keel.min()), float(tail.min())

    keel, tail = keel_and_tail(CONFIG, result)
    assert result.summary["min_clearance_m"] == pytest.approx(min(keel, tail), abs=1e-12)
    assert keel == pytest.approx(0.006, abs=0.001) and tail == pytest.approx(0.025, abs=0.001)
    # The tail at the centre of mass's height: it binds, and touches the cart (exit 1).
    low = with_values(CONFIG, {"uav.tail_z_m": 0.0})
    low_result = simulate_launch(low)
    keel, tail = keel_and_tail(low, low_result)
    assert tail < 0.0 < keel
    assert low_result.summary["min_clearance_m"] == pytest.approx(tail, abs=1e-12)
    assert low_result.summary["uav_outcome"] == "cart_contact" and low_result.exit_code == 1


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


def test_a_report_of_an_overlap_says_how_deep_not_a_negative_distance() -> None:
    # A clearance of -110.5 mm is an overlap of 110.5 mm: the line says so, with a positive depth.
    from catapult.simulate.separation import Separation

    line = Separation(min_clearance_m=-0.1105, min_time_s=0.25, contact_time_s=0.2).report()
    assert "reaches 110.5 mm into the deck (at" in line and "-110" not in line
    grazing = Separation(min_clearance_m=0.0, min_time_s=0.2, contact_time_s=0.2).report()
    assert "comes within 0 mm of the deck (at" in grazing
