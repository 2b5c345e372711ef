"""Tests of event location, rail contact, release modes, overrun, rejections and failure reports of
:mod:`catapult.simulate`.

References: analytic roots for the root finder; the event conditions themselves (a located contact has a
gap of zero to the gap rate times the bracket, a located overrun is at the end of the track); hand
computations of the rejected configurations' numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from catapult.model.parameters import CatapultConfig, with_values
from catapult.model.profiles import ProfileTable
from catapult.simulate import (
    CONTAINER_NAMES,
    EventKind,
    InputRejected,
    SimulationError,
    SimulationOptions,
    initial_state,
    integrators,
    simulate_launch,
)
from catapult.simulate.checks import zero_gap_capacity_N
from catapult.simulate.events import crossed, hermite_root, locate_crossing, predicted_crossing

#: An acceleration table that drives the default cart onto the rails (a hard start pitches it nose up
#: until the rear containers touch), then lets it coast so that the braking check passes.
HARD_START = ProfileTable("time_s", "acceleration_mps2", [0.0, 0.2, 0.25], [60.0, 60.0, 0.0])


# -- root finding --------------------------------------------------------------------------------------------


@settings(max_examples=50, deadline=None)
@given(root=st.floats(1e-6, 1.0 - 1e-6), curvature=st.floats(-0.9, 0.9))
def test_locate_crossing_brackets_the_root(root: float, curvature: float) -> None:
    # Reference: g(tau) = (tau - root)(1 + curvature (tau - root)), root known analytically, on a 1 ms step.
    h = 1e-3
    r = root * h

    def g(tau: float) -> float:
        return (tau - r) * (1 + curvature * (tau - r) / h)

    calls = []

    def fun(tau: float) -> tuple[float, np.ndarray]:
        calls.append(tau)
        return g(tau), np.array([tau])

    hit = locate_crossing(fun, h, g(0.0), g(h), np.array([h]), xtol=1e-9)
    assert hit.after - hit.before <= 1e-9
    assert hit.before <= r <= hit.after
    assert g(hit.after) >= 0.0 and hit.state[0] == hit.after
    assert len(calls) < 60


def test_hermite_guess_is_exact_for_a_cubic() -> None:
    # Reference: g(tau) = tau^3 - 0.5 tau (h = 1): the Hermite interpolant of a cubic is the cubic itself.
    guess = hermite_root(1.0, 0.0 - 1e-300, 0.5, -0.5, 2.5)
    assert guess == pytest.approx(math.sqrt(0.5), rel=1e-12)
    assert hermite_root(1.0, 1.0, -1.0, float("nan"), 0.0) is None
    # p(s) = -s^3 (g0 = 0, flat at 0): its only root is s = 0, not inside (0, 1) (a review found 0.0 returned)
    assert hermite_root(0.5, 0.0, -1.0, 0.0, -6.0) is None


@settings(max_examples=200, deadline=None)
@given(h=st.floats(1e-4, 10.0), g0=st.floats(-5.0, 5.0), g1=st.floats(-5.0, 5.0), d0=st.floats(-50.0, 50.0),
       d1=st.floats(-50.0, 50.0))
def test_hermite_root_is_the_smallest_root_inside(h: float, g0: float, g1: float, d0: float, d1: float) -> None:
    # Reference: numpy.roots (companion-matrix eigenvalues) of the same cubic in the step's unit time,
    # p(s) = (2 g0 + h d0 - 2 g1 + h d1) s^3 + (-3 g0 - 2 h d0 + 3 g1 - h d1) s^2 + h d0 s + g0, its smallest
    # real root in (0, 1) times h; away from double roots and the ends, where rounding decides.
    c = [2 * g0 + h * d0 - 2 * g1 + h * d1, -3 * g0 - 2 * h * d0 + 3 * g1 - h * d1, h * d0, g0]
    assume(abs(c[0]) + abs(c[1]) > 1e-6 and abs(g0) > 1e-6)
    roots = np.roots(c)
    slope = np.polyval(np.polyder(c), roots.real)
    assume(all(abs(r.imag) > 1e-6 or abs(s) > 1e-3 * max(map(abs, c)) for r, s in zip(roots, slope, strict=True)))
    inside = [r.real for r in roots if abs(r.imag) < 1e-9 and 1e-6 < r.real < 1.0 - 1e-6]
    assume(all(not (abs(r.imag) < 1e-9 and (abs(r.real) <= 1e-6 or abs(r.real - 1.0) <= 1e-6)) for r in roots))
    got = hermite_root(h, g0, g1, d0, d1)
    if inside:
        assert got == pytest.approx(min(inside) * h, rel=1e-9, abs=1e-12 * h)
    else:
        assert got is None


def test_crossed_counts_only_crossings_in_the_direction() -> None:
    before = np.array([-1.0, 1.0, 0.0, -1.0, np.nan])
    after = np.array([0.0, -0.5, 1.0, -0.5, 1.0])
    assert crossed(before, after, np.array([1, -1, 1, 1, 1])).tolist() == [True, True, False, False, False]
    assert crossed(before, after, np.array([-1, 1, -1, -1, -1])).tolist() == [False, False, False, False, False]


def test_predicted_crossing_is_exact_for_quadratics() -> None:
    # References: closed forms. A position 10 m short of its mark, from rest at 2 m/s^2, gets there after
    # sqrt(2 * 10 / 2) s; a speed of 5 m/s braked at 2 m/s^2 stops after 2.5 s; g = -1 + s + s^2 (rising)
    # crosses at the golden ratio's conjugate; g = -1 - s + s^2 / 2 (rising, first moving away) at 1 + sqrt(3).
    falling, rising = np.array([-1]), np.array([1])
    assert predicted_crossing(np.array([10.0]), np.array([0.0]), np.array([-2.0]), falling) == pytest.approx(
        math.sqrt(10.0), rel=1e-15)
    assert predicted_crossing(np.array([5.0]), np.array([-2.0]), np.array([0.0]), falling) == 2.5
    assert predicted_crossing(np.array([-1.0]), np.array([1.0]), np.array([2.0]), rising) == pytest.approx(
        (math.sqrt(5.0) - 1.0) / 2.0, rel=1e-15)
    assert predicted_crossing(np.array([-1.0]), np.array([-1.0]), np.array([1.0]), rising) == pytest.approx(
        1.0 + math.sqrt(3.0), rel=1e-15)


def test_predicted_crossing_takes_the_earliest_on_the_near_side() -> None:
    # Moving away and curving away never crosses; a function already past its crossing (above zero for a
    # rising one) does not count; a non-finite derivative is no prediction; of two, the earlier wins.
    assert predicted_crossing(np.array([-1.0]), np.array([-1.0]), np.array([-1.0]), np.array([1])) == math.inf
    assert predicted_crossing(np.array([1.0]), np.array([1.0]), np.array([0.0]), np.array([1])) == math.inf
    assert predicted_crossing(np.array([-1.0]), np.array([np.nan]), np.array([0.0]), np.array([1])) == math.inf
    two = predicted_crossing(np.array([3.0, -1.0]), np.array([-1.0, 0.5]), np.array([0.0, 0.0]),
                             np.array([-1, 1]))
    assert two == 2.0


#: Coefficients for the reference: zero, or well away from it (numpy.roots is no reference for a leading
#: coefficient of 1e-300, whose roots overflow).
COEFFICIENT = st.one_of(st.just(0.0), st.floats(-5.0, 5.0).filter(lambda v: abs(v) >= 1e-3))


@settings(max_examples=100, deadline=None)
@given(a=COEFFICIENT, b=COEFFICIENT, g0=st.floats(0.01, 5.0))
def test_predicted_crossing_is_the_smallest_positive_root(a: float, b: float, g0: float) -> None:
    # Reference: numpy.roots of the falling function g0 + b s + a s^2 / 2 (its smallest positive real root),
    # away from double roots (whose location rounding moves by sqrt(eps)).
    assume(abs(b * b - 2.0 * a * g0) > 1e-6)
    roots = [r.real for r in np.atleast_1d(np.roots([a / 2.0, b, g0] if a else [b, g0]))
             if abs(r.imag) < 1e-9 * max(1.0, abs(r)) and r.real > 0.0] if (a or b) else []
    expected = min(roots, default=math.inf)
    got = predicted_crossing(np.array([g0]), np.array([b]), np.array([a]), np.array([-1]))
    assert got == pytest.approx(expected, rel=1e-9) if math.isfinite(expected) else math.isinf(got)


# -- events of a launch --------------------------------------------------------------------------------------


@pytest.mark.slow  # launches with a counting integrator
def test_default_launch_integrates_each_segment_in_one_call(monkeypatch) -> None:
    # The calls are sized on the predicted release and stop (exact for a constant acceleration and a constant
    # brake force) and on the flight time: one integrator call per segment (each call restarts the solver),
    # plus the re-integrations that locate the two events.
    calls: list[tuple[str, int]] = []
    grid = integrators.TimeScaledIntegrator.grid

    def counted(self, t0, x0, q, dt, n):
        calls.append((self.name, self.call_steps(n)))
        return grid(self, t0, x0, q, dt, n)

    monkeypatch.setattr(integrators.TimeScaledIntegrator, "grid", counted)
    result = simulate_launch()
    assert [name for name, _ in calls] == ["pair_powered", "uav_flight", "cart_braking"]
    release, stop = result.release, result.event(EventKind.CART_STOPPED)
    assert release is not None and stop is not None
    # and no call integrates more than one chunk_steps (50 output steps of 1 ms) past the event it foresaw
    assert calls[0][1] * 1e-3 - release.time_s < (50 + 0.06 * 1045) * 1e-3
    assert calls[2][1] * 1e-3 - (stop.time_s - release.time_s) < (50 + 0.06 * 245) * 1e-3


@pytest.mark.slow  # about 2.5 s: builds the 250-step integrators of every segment
def test_call_lengths_do_not_change_the_launch() -> None:
    # Reference: the same launch in fixed calls of 250 output steps (14 calls instead of 3). Both integrate
    # the same equations at rtol 1e-8; the restarts differ, so they agree to the tolerance, not to rounding.
    fixed = simulate_launch(options=SimulationOptions(chunk_steps=250, max_chunk_steps=250)).summary
    sized = simulate_launch().summary
    for key in ("release_time_s", "release_speed_mps", "cart_stop_time_s", "cart_stop_position_m",
                "peak_accel_g", "min_gap_m", "min_clearance_m", "uav_height_gain_1s_m"):
        assert sized[key] == pytest.approx(fixed[key], rel=1e-7, abs=1e-10), key
    assert sized["outcome"] == fixed["outcome"] and sized["min_gap_container"] == fixed["min_gap_container"]


@pytest.mark.slow  # builds the segments' libraries for another granule (the monitor's block is part of them)
def test_calls_that_are_no_multiple_of_the_granule_give_the_same_launch() -> None:
    # Calls capped at 1,010 steps, no multiple of the 40-step granule: the monitor is then mapped step by step
    # instead of block by block. Reference: the default launch (same equations, rtol 1e-8).
    odd = simulate_launch(options=SimulationOptions(chunk_steps=40, max_chunk_steps=1010)).summary
    sized = simulate_launch().summary
    for key in ("release_time_s", "release_speed_mps", "cart_stop_time_s", "peak_accel_g", "min_gap_m",
                "min_clearance_m"):
        assert odd[key] == pytest.approx(sized[key], rel=1e-7, abs=1e-10), key


def test_rail_contact_stops_the_run_with_a_report() -> None:
    result = simulate_launch(profile=HARD_START)
    contact = result.contact
    assert contact is not None and result.exit_code == 1
    assert result.cart is None and result.uav is None and result.release is None
    # The event condition holds at the reported time: the container's gap is zero to within its rate
    # times the event bracket (1e-9 s), and every other gap is still open.
    last = result.attached.sample(-1)
    name = CONTAINER_NAMES[contact.container_index].replace("-", "_")
    event = result.event(EventKind.RAIL_CONTACT)
    assert event.bracket_s <= 1e-9
    assert abs(last[f"gap_{name}_m"]) <= abs(last[f"gap_rate_{name}_mps"]) * 1e-9 + 1e-15
    assert contact.time_s == result.attached.t[-1]
    assert contact.container in CONTAINER_NAMES and "rear" in contact.container
    assert contact.position_m == pytest.approx(last["x_track_m"]) and contact.speed_mps > 0.0
    assert result.summary["contact"]["container"] == contact.container
    assert result.summary["outcome"] == "rail_contact"
    assert "rail contact at t = " in contact.report() and contact.container in contact.report()


@pytest.mark.slow
def test_release_on_hook_force_happens_when_the_motor_stops() -> None:
    # Past the powered section the motor stops and the brake acts: the hook, which pushed the UAV, pulls it
    # back, so the longitudinal hook force falls through 0 N at the end of the powered section.
    config = with_values(CatapultConfig(), {"launch.release": "hook_force"})
    result = simulate_launch(config, options=SimulationOptions(uav_flight_time_s=0.2))
    powered_end, release = result.event(EventKind.POWERED_END), result.release
    assert powered_end is not None and release is not None
    assert release.time_s == powered_end.time_s
    hook = result.attached["hook_X_N"]
    assert hook[-2] > 0.0 >= hook[-1]


@pytest.mark.slow  # about 2 s (its own segments: a coasting pair); CI runs it
def test_early_release_coasts_then_brakes() -> None:
    config = with_values(CatapultConfig(), {"launch.release": "speed", "launch.release_speed_mps": 12.0})
    result = simulate_launch(config, options=SimulationOptions(uav_flight_time_s=0.2))
    kinds = [e.kind for e in result.events if e.phase == "cart"]
    assert kinds[0] is EventKind.POWERED_END and kinds[-1] is EventKind.CART_STOPPED
    stop = result.summary["cart_stop_position_m"]
    length = config.track.powered_length_m
    assert length < stop < length + config.track.braking_length_m
    assert abs(result.cart["v_track_mps"][-1]) <= 1e-6


@pytest.mark.slow  # a launch with a weak brake
def test_overrun_is_located_at_the_end_of_the_track() -> None:
    # Started at 25 m/s without thrust, the cart needs 25^2 / (2 * 62.5) = 5 m of braking after release,
    # more than the 4 m of track (the braking check estimates from rest, so it lets this start through).
    start = initial_state()
    start[6] = 25.0
    idle = ProfileTable("time_s", "thrust_N", [0.0], [0.0])
    result = simulate_launch(profile=idle, initial=start, options=SimulationOptions(uav_flight_time_s=0.1))
    overrun = result.event(EventKind.OVERRUN)
    config = CatapultConfig()
    assert overrun is not None and result.exit_code == 1 and result.summary["outcome"] == "overrun"
    end = config.track.powered_length_m + config.track.braking_length_m
    assert 0.0 <= overrun.position_m - end <= overrun.speed_mps * 1e-9 + 1e-12


@pytest.mark.slow  # a long UAV flight
def test_uav_flight_lasts_the_configured_time() -> None:
    result = simulate_launch(options=SimulationOptions(uav_flight_time_s=1.25))
    # The default UAV is released above its wing's stall-free flying speed and climbs (it does not reach the
    # ground within 1.25 s), so its free flight ends on the configured time, to the output rounding.
    assert result.uav is not None and result.event(EventKind.UAV_GROUND) is None
    assert result.uav.t[-1] - result.uav.t[0] == pytest.approx(1.25, abs=1e-12)
    assert result.summary["uav_height_gain_1s_m"] is not None


# -- rejections before integrating ---------------------------------------------------------------------------


def test_a_cart_that_cannot_levitate_is_rejected_with_the_numbers() -> None:
    config = with_values(CatapultConfig(), {"levitation.field_factor": 0.1})
    capacity = zero_gap_capacity_N(config)
    weight = 6.0 * 9.80665
    assert 4 * capacity < weight  # the hand check of this test's premise
    with pytest.raises(InputRejected, match="cannot levitate") as info:
        simulate_launch(config)
    message = str(info.value)
    assert f"{4 * capacity:.6g} N" in message and f"{weight:.6g} N" in message
    assert "levitation.field_factor = 0.1" in message and info.value.field == "levitation.field_factor"


def test_a_track_too_short_for_braking_is_rejected_with_the_numbers() -> None:
    config = with_values(CatapultConfig(), {"track.braking_length_m": 1.0})
    a, length = config.launch.acceleration_mps2, config.track.powered_length_m
    speed = math.sqrt(2 * a * length)  # the estimate for the constant acceleration, by hand
    needed = speed**2 / (2 * config.launch.brake_force_N / config.cart.mass_kg)
    with pytest.raises(InputRejected, match="too short") as info:
        simulate_launch(config)
    message = str(info.value)
    assert f"{speed:.6g} m/s" in message and f"{needed:.6g} m" in message
    assert "track.braking_length_m = 1.0 m" in message


def test_a_thrust_table_beyond_the_motor_is_rejected() -> None:
    table = ProfileTable("time_s", "thrust_N", [0.0, 1.0], [100.0, 500.0])
    with pytest.raises(InputRejected, match=r"values\[1\] = 500.0 N: expected \|thrust\| <= motor.max_force_N"):
        simulate_launch(profile=table)


# -- failures ------------------------------------------------------------------------------------------------


#: A UAV of 1e-30 kg (valid: the range is mass > 0) has free-flight accelerations of ~1e31 m/s^2 from its
#: thrust and lift alone: its state overflows in the first step after release.
FEATHER = {"uav.mass_kg": 1e-30}


def test_a_non_finite_state_stops_the_run_and_says_where() -> None:
    # The fixed-step integrator carries the overflow into the state: the engine reports the step and states.
    config = with_values(CatapultConfig(), FEATHER)
    with pytest.raises(SimulationError, match="non-finite state in the uav phase") as info:
        simulate_launch(config, integrator="rk")
    error = info.value
    assert error.phase == "uav" and "U_mps" in error.states
    # It happens in the first step after the release, at t = sqrt(2 L / a) (constant acceleration from rest
    # on the level track; 1e-6 s covers the integration error of rk with 1 ms steps).
    config = CatapultConfig()
    release_s = math.sqrt(2 * config.track.powered_length_m / config.launch.acceleration_mps2)
    assert error.time_s == pytest.approx(release_s, abs=1e-6)
    assert f"from t = {error.time_s:.9g} s to t = {error.time_s + 1e-3:.9g} s" in str(error)


def test_an_integrator_failure_reports_the_solver_status() -> None:
    config = with_values(CatapultConfig(), FEATHER)
    with pytest.raises(SimulationError, match="cvodes failed in the uav phase") as info:
        simulate_launch(config)
    assert info.value.status is not None and info.value.status.startswith("CV_")
    assert info.value.status in str(info.value)


def test_launch_vector_is_the_layout_packed_by_name() -> None:
    # Reference: the launch-vector layout packing {name: value} (names checked one by one), against the
    # concatenation of p and the launch values that launch_vector does without names.
    from catapult.model.parameters import P_NAMES, model_vector
    from catapult.simulate.thrust import HELD_THRUST, LAUNCH_NAMES, LAUNCH_VECTOR, launch_vector

    config = with_values(CatapultConfig(), {"launch.brake_force_N": 123.0, "cart.mass_kg": 4.5})
    q = launch_vector(config, acceleration_mps2=7.0, uav_thrust_N=3.0)
    values = {name: float(getattr(getattr(config, name.split(".")[0]), name.split(".")[1])) for name in LAUNCH_NAMES}
    # The held thrust of a sampled controller is 0 until the closed loop sets it.
    values.update({"launch.acceleration_mps2": 7.0, "launch.uav_thrust_N": 3.0, HELD_THRUST: 0.0})
    expected = LAUNCH_VECTOR.pack({**dict(zip(P_NAMES, model_vector(config), strict=True)), **values})
    assert q.tolist() == expected


def test_a_launch_vector_changed_in_place_reaches_every_function() -> None:
    # run_segment copies the launch vector: a caller who edits its array between two runs gets the new
    # values in the monitor too, not those its point calls kept. Reference: the same run given a fresh copy.
    from catapult.simulate.engine import run_segment
    from catapult.simulate.integrators import IntegratorSettings
    from catapult.simulate.segments import SegmentKind, segment_model
    from catapult.simulate.thrust import LAUNCH_VECTOR, ConstantAcceleration, launch_vector

    config = CatapultConfig()
    model = segment_model(SegmentKind.PAIR_POWERED, ConstantAcceleration(), None, config.launch.release,
                          IntegratorSettings.from_options(SimulationOptions()))
    q = launch_vector(config, acceleration_mps2=10.0, uav_thrust_N=0.0)
    x0 = initial_state(config)
    run_segment(model, q, 0.0, x0, t_limit=0.02, dt=1e-3, xtol=1e-9)
    q[LAUNCH_VECTOR.index("launch.acceleration_mps2")] = 15.0
    edited = run_segment(model, q, 0.0, x0, t_limit=0.02, dt=1e-3, xtol=1e-9)
    fresh = run_segment(model, q.copy(), 0.0, x0, t_limit=0.02, dt=1e-3, xtol=1e-9)
    np.testing.assert_array_equal(edited.monitor, fresh.monitor)
    np.testing.assert_array_equal(edited.x, fresh.x)
