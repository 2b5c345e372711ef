"""Every claim a default parameter's ``source`` makes about the simulated behaviour, checked on the simulation.

Each test quotes the claim (``catapult.model.parameters``, the field's ``source``) and checks it against a launch
simulated with the exported model; the arithmetic of a claim is redone here by hand (standard gravity,
``1/2 rho V^2 S C_L`` for the lift, ``v^2 = 2 a s``). Claims about the static levitation (the ~10 mm static
gap, ``F_y / F_z`` and the damping ratios) are checked in ``tests/test_parameters.py``.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from catapult.model.parameters import UAV, CatapultConfig, Launch, Motor, Track, with_values
from catapult.simulate import EventKind, SimulationOptions, simulate_launch


def _source(group: type, name: str) -> str:
    return next(f.metadata["source"] for f in fields(group) if f.name == name)


@pytest.fixture(scope="module")
def default():
    return simulate_launch(CatapultConfig())


@pytest.fixture(scope="module")
def two_g():
    # The 2 g, 8 m stroke the motor's sources size against (19.6 m/s^2).
    return simulate_launch(with_values(CatapultConfig(), {"launch.acceleration_mps2": 19.6}))


def test_acceleration_and_powered_length_give_15_3_mps(default) -> None:
    # launch.acceleration_mps2 and track.powered_length_m: "15.3 m/s after the 8 m powered section",
    # sqrt(2 a L) = sqrt(2 * 14.7 * 8) = 15.336 m/s; the simulated pair follows the commanded acceleration.
    assert "15.3 m/s" in _source(Launch, "acceleration_mps2") and "15.3 m/s" in _source(Track, "powered_length_m")
    assert default.summary["release_speed_mps"] == pytest.approx(math.sqrt(2 * 14.7 * 8.0), abs=1e-3)
    assert round(default.summary["release_speed_mps"], 1) == 15.3
    assert default.summary["peak_accel_g"] == pytest.approx(14.7 / 9.80665, rel=1e-3)  # "1.5 g"


def test_brake_stops_the_cart_within_the_braking_section(default, two_g) -> None:
    # launch.brake_force_N: "stops the cart within the braking section"; track.braking_length_m: "250 N on the
    # 4 kg cart stops it from 17.7 m/s in 2.5 m" (17.7^2 / (2 * 62.5) = 2.51 m; drag only shortens it).
    assert "within the braking section" in _source(Launch, "brake_force_N")
    track = CatapultConfig().track
    end = track.powered_length_m + track.braking_length_m
    for run in (default, two_g):
        assert run.summary["outcome"] == "stopped"
        assert track.powered_length_m < run.summary["cart_stop_position_m"] < end
    assert two_g.summary["release_speed_mps"] == pytest.approx(17.7, abs=0.05)
    braked = two_g.summary["cart_stop_position_m"] - track.powered_length_m
    assert braked <= 17.7**2 / (2 * 250.0 / 4.0) + 0.01


def test_motor_limits_against_the_2_g_stroke(two_g) -> None:
    # motor.max_force_N: "3x the 118 N needed to accelerate cart and UAV at 2 g" (6 kg x 19.6 m/s^2 = 117.6 N;
    # the UAV's 8 N propeller and the drag shift the simulated thrust by a few newtons);
    # motor.max_power_W: "2.9x the 2.1 kW (F v) needed at the end of a 2 g, 8 m stroke".
    assert "118 N" in _source(Motor, "max_force_N") and "2.1 kW" in _source(Motor, "max_power_W")
    attached = two_g.attached
    thrust = attached.monitored("thrust_N")
    power = thrust * attached["v_track_mps"]
    assert np.max(thrust) == pytest.approx(118.0, rel=0.03)
    assert 400.0 / np.max(thrust) == pytest.approx(3.0, abs=0.5)
    assert np.max(power) == pytest.approx(2100.0, rel=0.05)
    assert 6000.0 / np.max(power) == pytest.approx(2.9, abs=0.05)


def test_containers_spread_so_the_pitch_stiffness_holds_the_thrust_moment(default) -> None:
    # cart.container_x_m: "spread along a 0.6 m frame so the pitch stiffness holds the thrust moment": the
    # default launch pitches the cart but no container comes near its rail.
    assert default.contact is None
    assert default.summary["min_gap_m"] > 0.005


def test_a_4_degree_mount_lifts_the_uav_but_not_the_pair_off_its_rails() -> None:
    # uav.mount_pitch_rad: "at a 4 deg nose-up mount the wing lifts 1.7 times the UAV's weight at the 15.3 m/s
    # release, and the pair rises on its rails (largest gap 20 mm, still below the 25 mm cooling height: the
    # flux pinning holds it, no lift-off)". Lift by hand from the simulated angle of attack and airspeed of the
    # UAV at release: 1/2 rho V^2 S (C_L0 + C_L_alpha alpha).
    source = _source(UAV, "mount_pitch_rad")
    assert "1.7 times" in source and "20 mm" in source
    config = with_values(CatapultConfig(), {"uav.mount_pitch_rad": math.radians(4.0)})
    result = simulate_launch(config, options=SimulationOptions(uav_flight_time_s=0.5))
    uav, env = config.uav, config.environment
    start = result.uav.sample(0)
    lift = 0.5 * env.air_density_kgpm3 * start["airspeed_mps"] ** 2 * uav.wing_area_m2 * (
        uav.cl0 + uav.cl_alpha_per_rad * start["alpha_rad"])
    assert lift / (uav.mass_kg * env.gravity_mps2) == pytest.approx(1.7, abs=0.05)
    largest = float(np.max(result.attached.gaps))
    assert largest == pytest.approx(0.020, abs=0.0005)
    assert largest < config.levitation.field_cooling_height_m
    assert result.contact is None and result.release is not None


@pytest.mark.slow  # about 2.5 s: three launches (neutral controls, pitch hold, 12 m/s)
def test_release_speed_rationale_at_the_mounted_angle_of_attack(default) -> None:
    # launch.release_speed_mps: "At the mounted angle of attack (level mount) the wing then carries only ~78 %
    # of the UAV's weight: with neutral controls the UAV sinks ~17 mm before its nose-up moment (cm0 > 0)
    # makes it climb, with the pitch hold ~4 mm before it climbs 1.4 m in the first second; released at
    # 12 m/s with neutral controls it falls onto the cart coasting beneath it and reaches the ground within
    # 0.4 s". The lift at release is the elevator-free one: the elevator's lift (cl_delta_e delta_e) is added.
    source = _source(Launch, "release_speed_mps")
    assert "78 %" in source and "17 mm" in source and "4 mm" in source and "1.4 m" in source
    assert "0.4 s" in source
    config = CatapultConfig()
    neutral_gains = {"uav.pitch_hold_kp": 0.0, "uav.pitch_hold_kq_s": 0.0}
    neutral = simulate_launch(with_values(config, neutral_gains))
    uav, env = config.uav, config.environment
    start = neutral.uav.sample(0)
    lift = 0.5 * env.air_density_kgpm3 * start["airspeed_mps"] ** 2 * uav.wing_area_m2 * (
        uav.cl0 + uav.cl_alpha_per_rad * start["alpha_rad"])
    assert lift / (uav.mass_kg * env.gravity_mps2) == pytest.approx(0.78, abs=0.01)
    height = neutral.uav.height_m - neutral.uav.height_m[0]
    assert float(np.min(height)) == pytest.approx(-0.017, abs=0.001)
    assert uav.cm0 > 0 and neutral.summary["uav_height_gain_1s_m"] > 0.0
    held = default.uav.height_m - default.uav.height_m[0]
    assert float(np.min(held)) == pytest.approx(-0.004, abs=0.001)
    assert default.summary["uav_height_gain_1s_m"] == pytest.approx(1.4, abs=0.05)
    slow = simulate_launch(with_values(config, {"launch.release": "speed", "launch.release_speed_mps": 12.0,
                                                **neutral_gains}))
    ground = slow.event(EventKind.UAV_GROUND)
    assert ground is not None and ground.time_s - slow.release.time_s < 0.4
    # On its way down it first lands on the cart coasting beneath it (the first failure is the one reported).
    assert slow.separation.touched and slow.separation.contact_time_s < ground.time_s
    assert slow.summary["uav_outcome"] == "cart_contact" and slow.exit_code == 1


def test_tail_geometry_from_the_elevator_arm_and_the_tail_volume() -> None:
    # uav.tail_rear_x_m: "the elevator's lift 0.714 m behind the centre of mass (cl_delta_e_per_rad) taken as
    # the tail's quarter chord, tail volume 0.5 (0.061 m^2) at aspect ratio 4: chord 0.124 m, trailing edge
    # 0.714 + 0.75 x 0.124 = 0.807 m behind"; uav.tail_z_m: "boom along the top of the 60 mm deep pod (keel
    # 30 mm below the centre of mass)". Redone by hand: l_t = -c cm_de / cl_de, S_t = V_H S c / l_t, chord
    # sqrt(S_t / AR). The clearances it gives are checked in tests/test_separation.py.
    uav = UAV()
    source = _source(UAV, "tail_rear_x_m")
    arm = -uav.mean_chord_m * uav.cm_delta_e_per_rad / uav.cl_delta_e_per_rad
    area = 0.5 * uav.wing_area_m2 * uav.mean_chord_m / arm
    chord = math.sqrt(area / 4.0)
    for quoted in (f"{arm:.3f} m behind", f"({area:.3f} m^2)", f"chord {chord:.3f} m",
                   f"= {arm + 0.75 * chord:.3f} m behind"):
        assert quoted in source, quoted
    assert uav.tail_rear_x_m == -round(arm + 0.75 * chord, 2)
    assert "60 mm deep pod (keel 30 mm below" in _source(UAV, "tail_z_m")
    assert uav.tail_z_m == -uav.underside_z_m == -0.03
