"""The launch summary recomputed from the files it is written with, and peaks from the phases they describe.

References: the written CSV files themselves (``attached.csv``, ``cart.csv``, ``uav.csv``, 12 significant
digits, read back with ``numpy.genfromtxt``), recomputed here by hand, and a second launch that follows the
same trajectory up to the release.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig, with_values
from catapult.simulate import SimulationOptions, simulate_launch

#: The CSV's 12 significant digits.
CSV_REL = 1e-11


def _read(path: Path) -> np.ndarray:
    return np.genfromtxt(path, delimiter=",", names=True)


def _lasting(table: np.ndarray) -> np.ndarray:
    """The rows of samples of non-zero duration: a trailing row at the time of the row before it is a segment
    that starts and ends at the same instant."""
    t = table["t_s"]
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = t[1:] > t[:-1]
    return table[keep]


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict[str, np.ndarray], CatapultConfig]:
    config = CatapultConfig()
    result = simulate_launch(config)
    out = tmp_path_factory.mktemp("launch")
    result.write(out)
    tables = {name: _read(out / f"{name}.csv") for name in ("attached", "cart", "uav")}
    return result.summary, tables, config


def test_summary_agrees_with_the_written_csv(written) -> None:
    summary, tables, config = written
    attached, cart, uav = tables["attached"], tables["cart"], tables["uav"]
    g = config.environment.gravity_mps2
    gap_columns = [c for c in attached.dtype.names if c.startswith("gap_") and c.endswith("_m")]
    assert len(gap_columns) == 4
    expected = {
        "release_time_s": attached["t_s"][-1],
        "release_speed_mps": attached["v_track_mps"][-1],
        "release_position_m": attached["x_track_m"][-1],
        "peak_accel_g": np.max(np.abs(_lasting(attached)["accel_track_mps2"])) / g,
        "uav_peak_accel_g": np.max(np.abs(_lasting(attached)["uav_accel_x_mps2"])) / g,
        "min_gap_m": min(np.min([t[c] for c in gap_columns]) for t in (attached, cart)),
        "pitch_at_release_rad": attached["theta_rad"][-1],
        "uav_pitch_at_release_rad": uav["theta_rad"][0],
        "uav_airspeed_at_release_mps": uav["speed_mps"][0],
        "uav_height_gain_1s_m": np.interp(uav["t_s"][0] + 1.0, uav["t_s"], uav["height_m"]) - uav["height_m"][0],
        "cart_stop_position_m": cart["x_track_m"][-1],
        "cart_stop_time_s": cart["t_s"][-1],
        "max_thrust_N": np.max(np.abs(attached["thrust_N"])),
    }
    for key, value in expected.items():
        assert summary[key] == pytest.approx(float(value), rel=CSV_REL, abs=1e-12), key
    # The smallest gap's container is the column where it occurs.
    where = min((np.min(t[c]), c) for t in (attached, cart) for c in gap_columns)[1]
    assert where == f"gap_{summary['min_gap_container'].replace('-', '_')}_m"


@pytest.mark.slow  # about 6 s: builds the hook-force release segments into a fresh cache
def test_uav_peak_in_hook_force_release_mode_ignores_the_zero_length_braking_sample() -> None:
    # Released by the hook force at the end of the powered section, the pair's braking segment starts and ends
    # at the release instant (the issue: 3.64 g reported from that one sample, 1.61 g reached). Reference: the
    # same launch released at the end of the powered section follows the same trajectory up to the release,
    # so both peaks agree (to the event location, 1e-9 s).
    short = SimulationOptions(uav_flight_time_s=0.2)
    hook = simulate_launch(with_values(CatapultConfig(), {"launch.release": "hook_force"}), options=short)
    end = simulate_launch(CatapultConfig(), options=short)
    assert any(r.t[-1] == r.t[0] for r in hook.attached.runs)  # the zero-length segment is there
    for key in ("uav_peak_accel_g", "peak_accel_g"):
        assert hook.summary[key] == pytest.approx(end.summary[key], rel=1e-6), key
    assert hook.summary["uav_peak_accel_g"] < 2.0


def test_derived_channels_match_the_channel_table_and_unknown_names_are_named() -> None:
    # Reference: the full channel table of the same samples (the `channels` Function, every channel at once);
    # the derived channels are evaluated over the samples on request, not by the monitor during the run.
    result = simulate_launch()
    run = result.attached.runs[0]
    table = run.model.channel_table(run.t, run.x, run.launch_vector)
    for name in run.model.derived_names:
        column = table[:, run.model.channel_names.index(name)]
        np.testing.assert_allclose(run.monitored(name), column, rtol=1e-13, atol=1e-12, err_msg=name)
    assert set(run.model.derived_names) == {"thrust_N", "accel_track_mps2", "uav_accel_x_mps2", "hook_force_N"}
    with pytest.raises(KeyError, match="'hook_X_N' is not recorded by the PAIR_POWERED segment"):
        run.monitored("hook_X_N")


@pytest.mark.parametrize("count", [2, 49, 50, 51, 123])
def test_channel_table_by_blocks_matches_point_calls(count: int) -> None:
    # Reference: the channels Function at each point on its own (CasADi's DM call, no block, no padding);
    # the table goes through a compiled block of `chunk_steps` points, the last one padded.
    run = simulate_launch().attached.runs[0]
    times, states = run.t[:count], run.x[:count]
    table = run.model.channel_table(times, states, run.launch_vector)
    expected = np.vstack([np.array(run.model.channels(t, x, run.launch_vector)).ravel()
                          for t, x in zip(times, states, strict=True)])
    assert table.shape == (count, len(run.model.channel_names))
    np.testing.assert_allclose(table, expected, rtol=1e-14, atol=1e-14)


def test_channel_tables_read_from_two_threads_are_correct() -> None:
    # Reference: the same tables read one after the other. Two results of one segment model share its compiled
    # block and buffers (a review found concurrent reads wrong in 135-200 of 200 tables, and heap corruption).
    from catapult.model.parameters import with_values

    runs = [simulate_launch(config).attached.runs[0]
            for config in (CatapultConfig(), with_values(CatapultConfig(), {"cart.mass_kg": 4.4}))]
    assert runs[0].model is runs[1].model

    def read(k: int) -> np.ndarray:
        return runs[k].model.channel_table(runs[k].t, runs[k].x, runs[k].launch_vector)

    expected = [read(k) for k in (0, 1)]
    assert _wrong_in_two_threads(read, expected, 40, np.array_equal) == []


def test_the_smallest_gap_of_a_symmetric_launch_goes_to_the_first_tied_container() -> None:
    # Reference: the default launch is symmetric left-right (its rear-left and rear-right minima agree to
    # rounding), so the label is the first of the tied pair in CONTAINER_NAMES order, whatever the last ulp.
    from catapult.simulate.events import CONTAINER_NAMES

    result = simulate_launch()
    gaps = np.vstack([s.gaps for s in (result.attached, result.cart)])
    lowest = gaps.min(axis=0)
    tied = np.flatnonzero(lowest <= lowest.min() + 1e-12)
    assert len(tied) == 2 and abs(lowest[tied[0]] - lowest[tied[1]]) < 1e-12
    # (Its smallest gap is the front pair's as the cart alone rebounds after the release: with the dampers
    # fading with the gap the front pair dips to 6.49 mm there, below the rear pair's 6.66 mm while powered.)
    assert result.summary["min_gap_container"] == CONTAINER_NAMES[tied[0]] == "front-left"
    assert result.summary["min_gap_m"] == pytest.approx(lowest.min(), abs=1e-12)


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_launches_from_two_threads_equal_the_same_launches_one_after_the_other() -> None:
    # Reference: the same launches run sequentially. The segments' integrators share one buffer each, so
    # simulate_launch holds a lock (a review found the summaries of concurrent launches wrong before; without
    # the lock this test failed in about one run of three: a race, so it can only catch it sometimes).
    from catapult.model.parameters import with_values

    configs = (CatapultConfig(), with_values(CatapultConfig(), {"launch.acceleration_mps2": 12.0}))

    def launch(k: int) -> str:
        return simulate_launch(configs[k], options=SimulationOptions(uav_flight_time_s=0.3)).summary_json()

    expected = [launch(k) for k in (0, 1)]
    assert _wrong_in_two_threads(launch, expected, 20, str.__eq__) == []


def _wrong_in_two_threads(work, expected: list, times: int, same) -> list[int]:
    """Run ``work(k)`` ``times`` times in each of two threads (k = 0, 1); the ks whose result was not ``same``
    as ``expected[k]``."""
    import threading

    wrong: list[int] = []

    def run(k: int) -> None:
        for _ in range(times):
            if not same(work(k), expected[k]):
                wrong.append(k)

    threads = [threading.Thread(target=run, args=(k,)) for k in (0, 1)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return wrong


@pytest.mark.slow  # a launch of its own, with the attached-braking segment compiled: 2-5 s
def test_the_peak_acceleration_is_the_launch_s_not_the_attached_braking_s() -> None:
    # A release speed the powered section cannot reach (the paper's 1.5 g over 8 m gives 15.3 m/s): the pair
    # is braked attached after the powered section, at B / m = about 4.5 g, beyond the launch's command. The
    # summary's peak is the launch's, the constant-acceleration command a / g (to rounding), and the braking is
    # really in the run (its along-track acceleration reaches more than twice the command).
    config = with_values(CatapultConfig(), {"launch.release": "speed", "launch.release_speed_mps": 30.0})
    result = simulate_launch(config)
    command_g = config.launch.acceleration_mps2 / config.environment.gravity_mps2
    assert not result.summary["released"]
    braking = [r for r in result.attached.runs if r.t[-1] > r.t[0] and r.model.kind.law.value == "brake"]
    assert braking and max(np.max(np.abs(r.monitored("accel_track_mps2"))) for r in braking) > 2 * 9.80665 * command_g
    assert result.summary["peak_accel_g"] == pytest.approx(command_g, rel=1e-9)
