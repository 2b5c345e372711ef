"""Sweeps of optimisations on Dask against the serial sweep and the analytic optimum.

Reference: the smallest peak acceleration that reaches v over a powered length L is the constant v^2 / (2 L)
(the optimiser's own analytic check, section 8 launch); the serial sweep is the reference of the distributed
one within the solver's tolerance.
"""

from __future__ import annotations

import pytest

from catapult.optimal_control.sweep import sweep
from catapult.studies.sweeps import sweep_on_dask


@pytest.mark.slow
def test_columns_on_two_workers_match_the_serial_sweep_and_v2_over_2l():
    speeds, lengths = [12.0, 14.0], [8.0, 10.0]
    serial = sweep(target_speeds=speeds, powered_lengths=lengths, N=20, transcription="radau")
    spread = sweep_on_dask(target_speeds=speeds, powered_lengths=lengths, workers=2, N=20,
                           transcription="radau")
    assert [(p.powered_length_m, p.target_speed_mps) for p in spread.points] == \
        [(p.powered_length_m, p.target_speed_mps) for p in serial.points]
    for a, b in zip(spread.points, serial.points, strict=True):
        assert a.success and b.success
        # IPOPT's tolerance 1e-8 on a problem scaled to O(1): 1e-6 relative between two local optima.
        assert a.peak_accel_mps2 == pytest.approx(b.peak_accel_mps2, rel=1e-6)
        # Within 1e-3 of the analytic bound (the gaps' constraints and the node-only epigraph cost a little).
        assert a.peak_accel_mps2 == pytest.approx(a.target_speed_mps**2 / (2 * a.powered_length_m), rel=1e-3)
    assert [p.warm_start for p in spread.points] == [False, True, False, True]  # chained inside each column


@pytest.mark.slow
def test_cli_sweep_on_two_local_workers(tmp_path, capsys):
    import json

    from catapult.cli import main

    code = main(["optimize", "--sweep", "target_speed=12:14:2,powered_length=8:10:2", "-N", "20",
                 "--transcription", "radau", "--workers", "2", "--no-figures", "--json", "--out", str(tmp_path)])
    assert code == 0
    reply = json.loads(capsys.readouterr().out)
    peaks = sorted(p["peak_accel_mps2"] for p in reply["points"])
    # v^2 / (2 L) for (12, 14) m/s on (8, 10) m: 7.2, 9.0, 9.8, 12.25 m/s^2, within 1e-3 (see above).
    assert peaks == pytest.approx([7.2, 9.0, 9.8, 12.25], rel=1e-3)


def test_workers_without_a_sweep_are_refused(capsys):
    from catapult.cli import main

    assert main(["optimize", "--workers", "2", "--no-figures", "--no-verify"]) == 2
    assert "--workers" in capsys.readouterr().err
