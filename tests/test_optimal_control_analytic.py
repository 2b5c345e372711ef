"""Analytic optima on the decoupled catapult (``test_optimal_control_cases.DECOUPLED``: along-track m a = F).

* Minimal peak acceleration with only the target speed v and the powered length L binding, release at L:
  the constant acceleration a* = v^2 / (2 L) (the distance v^2 / (2 a_peak) <= L needs a_peak >= a*, and the
  constant profile reaches it). Every transcription represents a constant thrust and integrates the
  resulting double integrator exactly, so the answer holds to the NLP tolerance.
* Minimal time with only the force bound: bang-bang, F = F_max throughout, T = m v / F_max (Pontryagin; the
  distance m v^2 / (2 F_max) stays below L).
"""

from __future__ import annotations

import pytest
from test_optimal_control_cases import decoupled

from catapult.optimal_control import ConstraintKind, Objective, ReleasePosition, TranscriptionChoice, optimize

TARGET = 15.0
#: Multiple shooting (RK4 steps) costs ~3 s a solve here: a slow case (make test-slow, CI).
_SHOOTING = pytest.param(TranscriptionChoice.MULTIPLE_SHOOTING, marks=pytest.mark.slow, id="multiple-shooting")
TRANSCRIPTIONS = [TranscriptionChoice.RADAU,
                  pytest.param(TranscriptionChoice.LEGENDRE, marks=pytest.mark.slow, id="legendre"),  # 0.9 s
                  _SHOOTING]


@pytest.mark.parametrize("transcription", TRANSCRIPTIONS)
def test_minimal_peak_acceleration_is_the_constant_profile(transcription: TranscriptionChoice) -> None:
    config = decoupled()
    length = config.track.powered_length_m
    # A 1e-3 s weight on the time breaks the tie between the constant profile and "wait at rest, then the same
    # constant acceleration", which reaches the same peak in continuous time but not on the grid (the jump
    # from rest then falls inside an interval); it leaves the constant profile optimal.
    result = optimize(config, target_speed=TARGET, objective={Objective.PEAK_ACCELERATION: 1.0, Objective.TIME: 1e-3},
                      transcription=transcription, N=20, release=ReleasePosition.AT_END, thrust_starts_at_zero=False)
    a_star = TARGET**2 / (2.0 * length)
    # Reference: a* = v^2 / (2 L) (module docstring); 1e-4 relative (the brief), met with margin (IPOPT tol 1e-8).
    assert result.terms[Objective.PEAK_ACCELERATION] == pytest.approx(a_star, rel=1e-4)
    assert result.peak_accel_mps2 == pytest.approx(a_star, rel=1e-4)
    mass = config.cart.mass_kg + config.uav.mass_kg
    assert result.profile.thrust_N == pytest.approx(mass * a_star, rel=1e-4)  # constant thrust m a*
    assert result.release_time_s == pytest.approx(TARGET / a_star, rel=1e-4)
    assert ConstraintKind.PEAK_ACCEL in result.active_kinds


@pytest.mark.slow  # 0.5-2 s: default suite budget
@pytest.mark.parametrize("transcription", [TranscriptionChoice.RADAU, _SHOOTING])
def test_minimal_time_is_bang_bang(transcription: TranscriptionChoice) -> None:
    config = decoupled()
    result = optimize(config, target_speed=TARGET, objective=Objective.TIME, transcription=transcription, N=20,
                      thrust_starts_at_zero=False)
    force = config.motor.max_force_N
    mass = config.cart.mass_kg + config.uav.mass_kg
    # Reference: T = m v / F_max. 1e-5 relative: the interior point keeps F within ~mu/lambda of F_max
    # (measured 9e-7 with Radau, 2e-7 with RK4).
    assert result.release_time_s == pytest.approx(mass * TARGET / force, rel=1e-5)
    assert result.profile.thrust_N == pytest.approx(force, rel=1e-5)
    assert result.release_position_m == pytest.approx(mass * TARGET**2 / (2.0 * force), rel=1e-5)
    assert ConstraintKind.MAX_FORCE in result.active_kinds
