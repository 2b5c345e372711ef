"""The braking schedule of a profile (``catapult-profile/1``'s ``braking``) and the launch that follows it.

References: the schedule's own definition (each force held from its position to the next), written here as a
loop; the configuration's constant brake force, which a one-value schedule must reproduce to the integrator's
tolerance; a schedule whose two values are equal, which must not differ from one value; the motor's limit.
"""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig
from catapult.model.profiles import FORMAT, BrakeSchedule, ProfileError, ProfileTable, load_profile
from catapult.simulate import InputRejected, simulate_launch
from catapult.simulate.thrust import brake_spec, held


def _by_hand(positions: list[float], forces: list[float], x: float) -> float:
    value = forces[0]
    for k, f in zip(positions, forces, strict=True):
        if x >= k:
            value = f
    return value


def test_a_schedule_holds_each_force_from_its_position_to_the_next() -> None:
    positions, forces = [8.0, 8.5, 9.25], [150.0, 90.0, 210.0]
    schedule = BrakeSchedule(positions, forces)
    s = ca.SX.sym("s")
    symbolic = ca.Function("held", [s], [held(tuple(positions), tuple(forces), s)])
    for x in (0.0, 7.9, 8.0, 8.2, 8.5, 9.0, 9.25, 12.0):
        expected = _by_hand(positions, forces, x)
        assert schedule(x) == expected
        assert float(symbolic(x)) == expected


def test_a_schedule_round_trips_through_the_file(tmp_path) -> None:
    table = ProfileTable("time_s", "thrust_N", [0.0, 1.0], [0.0, 80.0], braking=BrakeSchedule([8.0, 9.0], [150, 100]))
    path = table.save(tmp_path / "profile.json")
    back = load_profile(path)
    assert back.braking is not None
    np.testing.assert_array_equal(back.braking.position_m, [8.0, 9.0])
    np.testing.assert_array_equal(back.braking.brake_force_N, [150.0, 100.0])
    assert json.loads(path.read_text())["braking"] == {"position_m": [8.0, 9.0], "brake_force_N": [150.0, 100.0]}


@pytest.mark.parametrize(("braking", "message"), [
    ({"position_m": [8.0, 8.0], "brake_force_N": [1.0, 2.0]}, "braking.position_m[1] = 8.0 after"),
    ({"position_m": [8.0], "brake_force_N": [-1.0]}, "braking.brake_force_N[0] = -1 N: expected a value >= 0"),
    ({"position_m": [8.0, 9.0], "brake_force_N": [1.0]}, "2 positions and 1 brake forces"),
    ({"position_m": [8.0]}, "expected an object with exactly the lists"),
    ({"position_m": [8.0], "brake_force_N": ["a"]}, "braking.brake_force_N[0] = \"a\": expected a number"),
    ([1, 2], "braking = a list: expected an object"),
])
def test_a_bad_schedule_is_refused_naming_the_field(tmp_path, braking, message) -> None:
    path = tmp_path / "profile.json"
    path.write_text(json.dumps({"format": FORMAT, "quantity": "thrust_N", "axis": "time_s", "knots": [0.0],
                                "values": [0.0], "braking": braking}))
    with pytest.raises(ProfileError, match="profile file .*" + message.replace("[", r"\[").replace("]", r"\]")) as info:
        load_profile(path)
    assert ": profile " not in str(info.value)  # the file is named once, the field after it


def _launch(braking: BrakeSchedule | None):
    config = CatapultConfig()
    a, length = config.launch.acceleration_mps2, config.track.powered_length_m
    t_end = (2 * length / a) ** 0.5
    mass = config.cart.mass_kg + config.uav.mass_kg
    # The paper's constant acceleration written as a thrust table (drag and the UAV's thrust aside: the release
    # comes a little early or late, which the comparison does not mind: both launches fly the same table).
    table = ProfileTable("time_s", "thrust_N", [0.0, t_end], [mass * a, mass * a], braking=braking)
    return simulate_launch(config, table)


@pytest.mark.slow  # three launches on the virtual machine (a table-driven launch is not compiled): 5-15 s
def test_a_one_value_schedule_brakes_like_the_configured_force() -> None:
    config = CatapultConfig()
    force = config.launch.brake_force_N
    plain = _launch(None)
    release = plain.release.position_m
    scheduled = _launch(BrakeSchedule([release], [force]))
    split = _launch(BrakeSchedule([release, release + 0.5], [force, force]))
    stop = plain.cart.t[-1], float(plain.cart["x_track_m"][-1])
    for other in (scheduled, split):
        assert other.summary["outcome"] == "stopped"
        assert other.cart.t[-1] == pytest.approx(stop[0], abs=1e-6)
        assert float(other.cart["x_track_m"][-1]) == pytest.approx(stop[1], abs=1e-6)


@pytest.mark.slow  # two launches on the virtual machine
def test_a_lighter_schedule_stops_later_and_one_beyond_the_motor_is_refused() -> None:
    config = CatapultConfig()
    force = config.launch.brake_force_N
    plain, light = _launch(None), _launch(BrakeSchedule([0.0], [0.6 * force]))
    assert float(light.cart["x_track_m"][-1]) > float(plain.cart["x_track_m"][-1])
    with pytest.raises(InputRejected, match=r"braking.brake_force_N\[0\] = 1000.0 N: expected a braking force <= "
                                            r"motor.max_brake_force_N"):
        _launch(BrakeSchedule([0.0], [1000.0]))
    assert brake_spec(None) is None
