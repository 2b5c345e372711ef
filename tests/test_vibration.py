"""Tests of :mod:`catapult.simulate.vibration` and the ripple figures: the gaps' spectrum and the launch over
the rails' ripple.

References: a synthetic sinusoid (its frequency and amplitude known); NumPy's FFT applied directly to a
simulated constant-speed crossing, whose excitation frequency is ``v / p_m`` by kinematics; constant-
acceleration kinematics for when the excitation crosses a mode (``t = f p_m / a``); the uniform rail's own
launch; translation invariance of a uniform rail; the faded damping written out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import ripple_reference

from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.runtime.functions import load
from catapult.simulate import (
    ConstantAcceleration,
    EventKind,
    InputRejected,
    SimulationOptions,
    initial_state,
    simulate_launch,
)
from catapult.simulate.plots import ripple_figure, spectrum_figure
from catapult.simulate.vibration import gap_spectrum, ripple_response

NO_AIR = {"cart.drag_area_m2": 0.0, "uav.wing_area_m2": 1e-12, "launch.uav_thrust_N": 0.0}
SHORT_AFTER = {"uav_flight_time_s": 0.01, "max_cart_time_s": 0.01}


def test_spectrum_of_a_sinusoid_shows_its_frequency_and_amplitude() -> None:
    # Reference: A sin(2 pi f t) on a bin of the FFT (f = 40 / T) with a Hann window, amplitude-corrected, shows
    # A at f (1 %: np.hanning is the symmetric window, 1/n from periodic); the mean is removed first.
    t = np.linspace(0.0, 2.0, 4001)
    f, a = 20.0, 3e-4
    gaps = 0.01 + np.outer(a * np.sin(2 * math.pi * f * t), [1.0, 0.5, 0.25, 0.0])
    spectrum = gap_spectrum(t, gaps)
    frequency, amplitude = spectrum.peak(min_frequency_hz=1.0)
    assert frequency == pytest.approx(f, abs=1 / 2.0)
    assert amplitude == pytest.approx(a, rel=0.01)
    assert spectrum.peak(container=1)[1] == pytest.approx(a / 2, rel=0.01)
    assert spectrum.amplitude_m[:, 3].max() < 1e-15
    assert spectrum.sample_step_s == pytest.approx(5e-4, rel=1e-12)


def test_spectrum_rejects_bad_samples() -> None:
    t = np.linspace(0.0, 1.0, 20)
    with pytest.raises(ValueError, match=r"gaps has shape \(20, 3\): expected \(20, 4\)"):
        gap_spectrum(t, np.zeros((20, 3)))
    with pytest.raises(ValueError, match="at least 8"):
        gap_spectrum(t[:5], np.zeros((5, 4)))
    with pytest.raises(ValueError, match="strictly increasing"):
        gap_spectrum(t[::-1], np.zeros((20, 4)))
    with pytest.raises(ValueError, match="step_s = -1"):
        gap_spectrum(t, np.zeros((20, 4)), step_s=-1)
    with pytest.raises(ValueError, match="min_frequency_hz = 1000"):
        gap_spectrum(t, np.zeros((20, 4))).peak(min_frequency_hz=1000.0)


@pytest.mark.parametrize("speed", [1.0, 2.0])
def test_constant_speed_crossing_shows_v_over_pitch_in_the_gap_spectrum(speed: float) -> None:
    # Reference: kinematics. A container moving at constant v over a rail whose field varies with period p_m
    # feels it at f = v / p_m (20 and 40 Hz here, far from the modes). The motor holds zero acceleration
    # exactly (ConstantAcceleration(0): the model is affine in the thrust), so v stays constant. After 1 s the
    # start's transient (the modes, 10 % of critical) has decayed to 3 % and the gap's spectrum, taken here by
    # NumPy's FFT directly (Hann window, 2 s at 1 kHz), peaks at v / p_m within one bin (0.5 Hz);
    # gap_spectrum finds the same line.
    config = with_values(CatapultConfig(), {**NO_AIR, "levitation.ripple_amplitude": 0.2})
    start = initial_state(config)
    start[6] = speed
    result = simulate_launch(config, ConstantAcceleration(0.0), initial=start,
                             options=SimulationOptions(max_attached_time_s=3.0, **SHORT_AFTER))
    assert result.event(EventKind.TIME_LIMIT) is not None
    assert np.ptp(result.attached["v_track_mps"]) < 1e-9
    t, gaps = result.attached.t, result.attached.gaps
    keep = t >= 1.0
    y = gaps[keep, 0] - gaps[keep, 0].mean()
    window = np.hanning(y.size)
    amplitude = np.abs(np.fft.rfft(y * window))
    frequencies = np.fft.rfftfreq(y.size, float(np.median(np.diff(t))))
    expected = speed / config.levitation.ripple_pitch_m
    resolution = 1.0 / (t[keep][-1] - t[keep][0])
    assert abs(frequencies[np.argmax(amplitude)] - expected) <= resolution
    peak_hz, peak_m = gap_spectrum(t[keep], gaps[keep]).peak(container=0, min_frequency_hz=1.0)
    assert abs(peak_hz - expected) <= resolution
    assert peak_m == pytest.approx(2 * amplitude.max() / window.sum(), rel=1e-6)


@pytest.fixture(scope="module")
def response():
    config = with_values(CatapultConfig(), {"levitation.ripple_amplitude": 0.1, "levitation.joint_depth": 0.2})
    return ripple_response(config, options=SimulationOptions(output_step_s=2e-4, **SHORT_AFTER))


def test_ripple_response_crosses_the_modes_where_kinematics_says(response) -> None:
    # Reference: constant acceleration a from rest, so the excitation v / L reaches the mode's damped
    # frequency f at t = f L / a, x = (f L)^2 / (2 a) (1e-6 s: the crossing is interpolated on 0.2 ms samples
    # of an exactly linear speed); the sweep rate is a / L.
    config = response.rippled.config
    a = config.launch.acceleration_mps2
    assert {(c.excitation, c.mode.name) for c in response.crossings} == {
        ("magnet pitch", "heave"), ("magnet pitch", "pitch"), ("joints", "heave"), ("joints", "pitch")}
    for c in response.crossings:
        lev = config.levitation
        length = lev.ripple_pitch_m if c.excitation == "magnet pitch" else lev.joint_spacing_m
        assert c.speed_mps == pytest.approx(c.mode.frequency_hz * length, rel=1e-12)
        assert c.time_s == pytest.approx(c.speed_mps / a, abs=1e-6)
        assert c.position_m == pytest.approx(c.speed_mps**2 / (2 * a), abs=1e-6)
        assert c.sweep_rate_hz_per_s == pytest.approx(a / length, rel=1e-6)
    # The modes crossed are the uniform rail's (the mean field): the default pair's heave and pitch.
    assert {m.name for m in response.modes} >= {"heave", "pitch"}


def test_ripple_response_is_the_difference_from_the_uniform_rail(response) -> None:
    # Reference: the uniform rail's launch, simulated here on its own (ripple and joints zero), and the
    # response's own time series: the deviation is rippled minus uniform gaps (1e-12 m at common samples).
    flat = with_values(response.rippled.config, {"levitation.ripple_amplitude": 0.0, "levitation.joint_depth": 0.0})
    uniform = simulate_launch(flat, options=response.uniform.options)
    np.testing.assert_allclose(response.uniform.attached.gaps, uniform.attached.gaps, rtol=0, atol=1e-15)
    n = response.time_s.size
    np.testing.assert_array_equal(response.time_s, uniform.attached.t[:n])
    rippled = response.rippled.attached
    common = np.isin(rippled.t, response.time_s)
    np.testing.assert_allclose(response.gap_deviation_m[np.isin(response.time_s, rippled.t)],
                               rippled.gaps[common] - uniform.attached.gaps[:n][np.isin(response.time_s, rippled.t)],
                               rtol=0, atol=1e-12)
    summary = response.summary()
    assert summary["gap_dip_m"] == pytest.approx(uniform.summary["min_gap_m"] - response.rippled.summary["min_gap_m"],
                                                 rel=1e-12)
    assert summary["max_gap_deviation_m"] == pytest.approx(
        response.gap_deviation_m.flat[np.argmax(np.abs(response.gap_deviation_m))], rel=1e-15)
    # The ripple is felt: a dip below the uniform rail's smallest gap, and both excitations in the spectrum.
    assert summary["gap_dip_m"] > 0.0 and summary["rms_gap_deviation_m"] > 1e-5
    fig = ripple_figure(response)
    assert len(fig.axes) == 3
    assert len(spectrum_figure(response.spectrum, response.modes).axes) == 1


def test_a_uniform_rail_has_no_ripple_to_study() -> None:
    with pytest.raises(InputRejected, match=r"levitation\.ripple_amplitude = 0 and levitation\.joint_depth = 0"):
        ripple_response(CatapultConfig())


# -- the exported model over a uniform and a rippled rail -------------------------------------------------------


def test_a_uniform_rail_is_the_same_everywhere_along_the_track() -> None:
    # Exact identity: with ripple_amplitude = joint_depth = 0 (the defaults) nothing in cart_ode depends on
    # the position along the rails, so the derivative at x_f shifted by 0.3137 m and 2.71 m equals the one at
    # 0 to rounding (1e-12 relative); over a rippled rail it does not (the levitation changes by ~1 %).
    state = initial_state(CatapultConfig()) + np.array([0.0, 0.001, 0.0005, 0.01, 0.02, 0.0, 3.0, 0.1, 0.05,
                                                        0.1, 0.2, 0.0])
    ode = load("cart_ode")
    for values, same in (({}, True), ({"levitation.ripple_amplitude": 0.1, "levitation.joint_depth": 0.2}, False)):
        p = model_vector(with_values(CatapultConfig(), values))
        here = np.array(ode(state, [90.0, 8.0], p)).ravel()
        for shift in (0.3137, 2.71):
            there = np.array(ode(state + shift * np.eye(12)[0], [90.0, 8.0], p)).ravel()
            if same:
                np.testing.assert_allclose(there, here, rtol=1e-12, atol=1e-12)
            else:
                assert np.max(np.abs(there - here)) > 1e-2


@pytest.mark.parametrize("fade", [0.0, 1.0])
def test_the_exported_dampers_fade_with_the_gap(fade: float) -> None:
    # Reference: section 6 by hand. A level cart sinking at W with the pole at height 40 mm + dz has every
    # gap g = 10 mm + dz and gap rate -W (exact kinematics of a translating body), so the dampers add
    # -4 c(g) W to the levitation's Z (z down) with c(g) = c_z exp(-n (g - h_ref) / lam): 1e-9 relative.
    config = with_values(CatapultConfig(), {"levitation.damping_fade_exponent": fade})
    lev = config.levitation
    p = model_vector(config)
    outputs = load("cart_outputs")
    for dz in (-0.004, 0.0, 0.006):
        still = np.zeros(12)
        still[2] = -(config.cart.container_z_m + 0.01 + dz)
        moving = still.copy()
        moving[8] = 0.2
        a = outputs.call({"x": still, "u": [0.0, 0.0], "p": p})
        b = outputs.call({"x": moving, "u": [0.0, 0.0], "p": p})
        gap = float(np.array(a["gaps"]).ravel()[0])
        assert gap == pytest.approx(0.01 + dz, abs=1e-15)
        c = ripple_reference.damping(gap, lev.vertical_damping_Nspm, lev)
        extra = float(np.array(b["levitation"]).ravel()[2] - np.array(a["levitation"]).ravel()[2])
        assert extra == pytest.approx(-4 * c * 0.2, rel=1e-9)
        if fade == 0.0 or dz == 0.0:
            assert c == pytest.approx(lev.vertical_damping_Nspm, rel=1e-15)
