"""Monte Carlo studies: analytic failure probability, identical tables on every engine, resume, failures kept.

References: the release speed of a constant-acceleration launch over the powered length L is sqrt(2 a L)
(the paper's section 8 launch), so with a ~ N(mu, sd) the probability of releasing below v_min is
Phi((v_min^2 / (2 L) - mu) / sd) from the normal CDF; the serial in-process run is the reference of the
distributed ones (bit-identical rows are required, not approximate ones).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from catapult.cli import main
from catapult.studies import OUTPUT_COLUMNS, StudyError, load_study, run_study

ACCEL_STUDY = {
    "uncertainty": {"launch.acceleration_mps2": {"distribution": "normal", "sd": 1.0}},
    "requirements": {"min_release_speed_mps": 15.0},
}
MIXED_STUDY = {
    "uncertainty": {
        "levitation.reference_force_N": {"distribution": "normal", "relative_sd": 0.1},
        "cart.mass_kg": {"distribution": "uniform", "relative_half_width": 0.05},
        "uav.cg_x_m": {"distribution": "truncated_normal", "sd": 0.005, "lower": -0.01, "upper": 0.01},
    },
    "requirements": {"min_gap_m": 0.006},
}
N_MIXED = 12


def _toml(path: Path, study: dict) -> Path:
    import tomli_w

    path.write_text(tomli_w.dumps(study))
    return path


@pytest.fixture(scope="module")
def serial_mixed(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return run_study(load_study(MIXED_STUDY), N_MIXED, 11, out, workers=1, chunk_size=3, progress=None,
                     figures=False), out


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_failure_probability_of_a_normal_acceleration_matches_the_normal_cdf(tmp_path):
    n, length = 40, 8.0
    result = run_study(load_study(ACCEL_STUDY), n, 3, tmp_path, sampling="lhs", workers=1, progress=None,
                       figures=False)
    a = result.column("launch.acceleration_mps2")
    v = result.column("release_speed_mps")
    # Each launch: v = sqrt(2 a L) to 1e-8 (the integrator's tolerance), so the failure set is a < v_min^2/(2L).
    np.testing.assert_allclose(v, np.sqrt(2.0 * a * length), rtol=1e-8)
    a_crit = 15.0**2 / (2.0 * length)
    failed = result.column("status") != "ok"
    np.testing.assert_array_equal(failed, a < a_crit)
    p = stats.norm.cdf((a_crit - 14.7) / 1.0)
    entry = result.statistics["failure"]["min_release_speed_mps"]
    # A Latin hypercube puts one sample in each of n equal-probability strata: k is within 1 of n p.
    assert abs(entry["count"] - n * p) <= 1.0
    lo, hi = entry["wilson_ci95"]
    assert lo < p < hi
    assert result.statistics["failure"]["any"]["count"] == entry["count"]
    # The release speed rises with the acceleration: rank correlation exactly 1.
    assert result.statistics["spearman"]["release_speed_mps"]["launch.acceleration_mps2"] == pytest.approx(1.0)


def test_a_failing_sample_is_an_outcome_not_a_crash(tmp_path):
    # A 60 % weaker levitation law cannot carry the cart (rejected before integrating, exit 2 for one
    # launch); in a study it is a recorded failure with its reason.
    study = load_study({"uncertainty": {"levitation.reference_force_N": {
        "distribution": "uniform", "relative_half_width": 0.9}}})
    lines = io.StringIO()
    result = run_study(study, 8, 2, tmp_path, sampling="lhs", progress=lines, figures=False)
    statuses = {r["status"] for r in result.rows}
    failures = sum(r["status"] != "ok" for r in result.rows)
    last = lines.getvalue().splitlines()[-1]
    assert last.startswith("montecarlo: 8/8 samples, ") and last.endswith(f"ETA 0 s, {failures} failures so far")
    assert "input_rejected" in statuses and "ok" in statuses
    rejected = [r for r in result.rows if r["status"] == "input_rejected"]
    assert all("levitate" in r["reason"] for r in rejected)
    assert all(r["release_speed_mps"] is None for r in rejected)
    assert result.statistics["failure"]["input_rejected"]["count"] == len(rejected)


def test_table_and_statistics_files(serial_mixed):
    result, out = serial_mixed
    with (out / "samples.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [int(r["sample"]) for r in rows] == list(range(N_MIXED))
    assert list(rows[0]) == ["sample", *MIXED_STUDY["uncertainty"], *OUTPUT_COLUMNS]
    for r, kept in zip(rows, result.rows, strict=True):
        assert float(r["cart.mass_kg"]) == kept["cart.mass_kg"]  # repr round trip: exact
    stats_file = json.loads((out / "statistics.json").read_text())
    assert stats_file["samples"] == N_MIXED
    gaps = result.column("min_gap_m")
    assert stats_file["outputs"]["min_gap_m"]["quantiles"]["0.5"] == pytest.approx(
        float(np.nanmedian(gaps)), rel=1e-15)
    assert stats_file["failure"]["min_gap_m"]["count"] == int(np.sum(gaps < 0.006))


@pytest.mark.slow
def test_two_local_workers_give_the_serial_table(serial_mixed, tmp_path):
    reference, _ = serial_mixed
    result = run_study(load_study(MIXED_STUDY), N_MIXED, 11, tmp_path, workers=2, chunk_size=2, progress=None,
                       figures=False)
    assert result.engine == "local:2"
    assert result.rows == reference.rows


def test_resume_after_an_interruption_launches_only_what_is_missing(serial_mixed, tmp_path):
    reference, _ = serial_mixed
    study = load_study(MIXED_STUDY)
    seen = []

    def interrupt(rows):
        seen.append([r["sample"] for r in rows])
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(study, N_MIXED, 11, tmp_path, workers=1, chunk_size=3, progress=None, figures=False,
                  on_chunk=interrupt)
    kept = sorted((tmp_path / "chunks").glob("*.json"))
    assert len(kept) == 2
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in kept}
    with pytest.raises(StudyError, match="--resume"):
        run_study(study, N_MIXED, 11, tmp_path, workers=1, progress=None, figures=False)
    with pytest.raises(StudyError, match="seed"):
        run_study(study, N_MIXED, 12, tmp_path, workers=1, resume=True, progress=None, figures=False)
    launched = []
    result = run_study(study, N_MIXED, 11, tmp_path, workers=1, chunk_size=3, resume=True, progress=None,
                       figures=False, on_chunk=lambda rows: launched.extend(r["sample"] for r in rows))
    assert sorted(launched) == list(range(6, N_MIXED)) and result.computed == 6
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in kept} == before
    assert result.rows == reference.rows


@pytest.mark.parametrize(("table", "field"), [
    ('"cart.mass_kgg" = { distribution = "normal", sd = 0.1 }', "cart.mass_kgg"),
    ('"cart.mass_kg" = { distribution = "normal", relative_sd = -0.1 }', "cart.mass_kg"),
    ('"cart.mass_kg" = { distribution = "uniform", half_width = 0.1, lower = 4.2 }', "cart.mass_kg"),
])
def test_cli_refuses_bad_tables_with_exit_2_naming_the_field(tmp_path, capsys, table, field):
    path = tmp_path / "u.toml"
    path.write_text(f"[uncertainty]\n{table}\n")
    code = main(["montecarlo", "--samples", "4", "--seed", "1", "--uncertainty", str(path), "--out",
                 str(tmp_path / "out"), "--json"])
    assert code == 2
    reply = json.loads(capsys.readouterr().out)
    assert reply["exit_code"] == 2 and field in reply["error"]
    assert not (tmp_path / "out").exists()


def test_cli_refuses_bad_options_with_exit_2(tmp_path, capsys):
    path = _toml(tmp_path / "u.toml", ACCEL_STUDY)
    assert main(["montecarlo", "--samples", "0", "--seed", "1", "--uncertainty", str(path),
                 "--out", str(tmp_path / "o")]) == 2
    assert "--samples = 0" in capsys.readouterr().err
    assert main(["montecarlo", "--samples", "3", "--seed", "1", "--uncertainty", str(path), "--workers", "1",
                 "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path / "o")]) == 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_workers(address: str, count: int, timeout: float = 60.0) -> None:
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(count, timeout=timeout)


class _DaskCluster:
    """A real ``dask scheduler`` and ``dask worker`` processes on 127.0.0.1 (a random free port)."""

    def __init__(self, workers: int) -> None:
        self.address = f"tcp://127.0.0.1:{_free_port()}"
        env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
        dask = [sys.executable, "-m", "dask"]
        self.scheduler = subprocess.Popen(
            [*dask, "scheduler", "--host", "127.0.0.1", "--port", self.address.rsplit(":", 1)[1],
             "--no-dashboard"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.workers = [subprocess.Popen(
            [*dask, "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
             "--death-timeout", "60"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for _ in range(workers)]

    def close(self) -> None:
        # The scheduler's own shutdown closes it at once; a worker that has run the study's tasks does not always
        # exit on it nor on SIGTERM (it waited out a 20 s grace period), so what still runs after 2 s is killed.
        from distributed import Client

        with contextlib.suppress(Exception):
            with Client(self.address, timeout="5s") as client:
                client.shutdown()
        for proc in [*self.workers, self.scheduler]:
            if proc.poll() is None:
                proc.terminate()
        for proc in [*self.workers, self.scheduler]:
            try:
                proc.wait(timeout=2)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.fixture
def dask_cluster(request):
    cluster = _DaskCluster(getattr(request, "param", 1))
    try:
        _wait_for_workers(cluster.address, len(cluster.workers))
        yield cluster
    finally:
        cluster.close()


@pytest.mark.slow  # starts and stops a Dask scheduler: 5 s
def test_cli_study_on_an_existing_scheduler(serial_mixed, dask_cluster, tmp_path, capsys):
    _, reference_out = serial_mixed
    path = _toml(tmp_path / "u.toml", MIXED_STUDY)
    out = tmp_path / "out"
    code = main(["montecarlo", "--samples", str(N_MIXED), "--seed", "11", "--uncertainty", str(path),
                 "--scheduler", dask_cluster.address, "--chunk-size", "4", "--no-figures", "--json", "--out",
                 str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    reply = json.loads(captured.out)
    assert reply["engine"] == dask_cluster.address and reply["computed"] == N_MIXED
    assert "montecarlo:" not in captured.err  # silent under --json
    assert (out / "samples.csv").read_bytes() == (reference_out / "samples.csv").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("dask_cluster", [2], indirect=True)
def test_a_killed_worker_still_gives_every_sample_once(serial_mixed, dask_cluster, tmp_path):
    reference, _ = serial_mixed
    study = load_study(MIXED_STUDY)
    victim = dask_cluster.workers[0]
    first = threading.Event()

    def kill_after_first(rows):
        if not first.is_set():
            first.set()
            os.kill(victim.pid, signal.SIGKILL)

    result = run_study(study, N_MIXED, 11, tmp_path, scheduler=dask_cluster.address, chunk_size=1,
                       progress=None, figures=False, on_chunk=kill_after_first)
    assert victim.wait(timeout=10) == -signal.SIGKILL
    assert [r["sample"] for r in result.rows] == list(range(N_MIXED))
    assert result.rows == reference.rows
    assert len(list((tmp_path / "chunks").glob("*.json"))) == N_MIXED


@pytest.mark.slow  # about 2 s: a six-launch study with every figure rendered
def test_figures_are_written(tmp_path):
    result = run_study(load_study(MIXED_STUDY), 6, 1, tmp_path, workers=1, progress=None)
    names = {p.name for p in result.written}
    assert {"distributions.png", "tornado.svg", "worst_inputs.png"} <= names
    assert all(p.stat().st_size > 1000 for p in result.written)
    assert math.isfinite(result.elapsed_s) and result.elapsed_s > 0


def test_parquet_without_pyarrow_is_a_clear_error(tmp_path, monkeypatch):
    # sys.modules[name] = None makes `import name` raise ImportError, as on a machine without pyarrow.
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    with pytest.raises(StudyError, match="pyarrow is not installed") as info:
        run_study(load_study(ACCEL_STUDY), 2, 1, tmp_path, workers=1, progress=None, figures=False, parquet=True)
    assert info.value.field == "--parquet"
    assert list(tmp_path.iterdir()) == []  # refused before any launch or file


@pytest.mark.slow
def test_sobol_indices_of_a_one_input_output(tmp_path):
    # Saltelli design (SALib): the release speed sqrt(2 a L) depends on the acceleration alone (the commanded
    # acceleration is exact to 1e-9), not on the UAV's zero-lift coefficient, so the acceleration's first-order
    # and total Sobol' indices are exactly 1 and the other's 0. Tolerances: 0.1 for the estimates from N = 32
    # base points (SALib's own 95 % bootstrap half-width is ~0.4 here, so also within that), 1e-6 for the index
    # of an input that changes the output only by rounding.
    pytest.importorskip("SALib", reason="Sobol' indices need SALib, an optional dependency")
    study = load_study({"uncertainty": {
        "launch.acceleration_mps2": {"distribution": "uniform", "half_width": 1.0},
        "uav.cl0": {"distribution": "uniform", "half_width": 0.05}}})
    result = run_study(study, 32 * 4, 5, tmp_path, sampling="saltelli", workers=1, progress=None, figures=False)
    sobol = result.statistics["sobol"]["release_speed_mps"]
    for index in ("S1", "ST"):
        assert sobol[index]["launch.acceleration_mps2"] == pytest.approx(1.0, abs=0.1)
        assert abs(sobol[index]["launch.acceleration_mps2"] - 1.0) <= sobol[f"{index}_conf"]["launch.acceleration_mps2"]
        assert abs(sobol[index]["uav.cl0"]) < 1e-6
        # Flagged when the interval S +- conf reaches zero: not the index near 1 (conf ~0.4 here).
        assert sobol[f"{index}_unresolved"]["launch.acceleration_mps2"] is False
    with pytest.raises(StudyError, match="N x 4") as info:
        run_study(study, 30, 5, tmp_path / "b", sampling="saltelli", workers=1, progress=None, figures=False)
    assert info.value.field == "--samples"


def _sigint_later(delay_s: float) -> subprocess.Popen:
    """SIGINT to this process from another one after ``delay_s``: a real signal, which arrives whatever this
    process is doing (inside a CasADi integrator, as a Ctrl-C does), unlike one sent from a thread here."""
    return subprocess.Popen(["sh", "-c", f"sleep {delay_s}; kill -INT {os.getpid()}"])


def _interrupted_then_resumed(study, reference, out: Path, delay_s: float) -> None:
    """Interrupt a study after its first chunk, check that only whole chunks of the reference stay on disk,
    resume it and check that the table is the uninterrupted one."""
    killers = []

    def first_chunk_written(rows):
        if not killers:
            killers.append(_sigint_later(delay_s))
        else:  # the study must not finish before the signal comes (a fast machine runs the rest in 0.1 s)
            killers[0].wait()

    with pytest.raises(KeyboardInterrupt):
        try:
            run_study(study, N_MIXED, 11, out, workers=1, chunk_size=3, progress=None, figures=False,
                      on_chunk=first_chunk_written)
        finally:
            killers[0].wait()
    assert killers[0].returncode == 0
    assert not (out / "samples.csv").exists()  # stopped by the signal, not after the study was complete
    expected = {r["sample"]: r for r in reference.rows}
    for path in sorted((out / "chunks").glob("*.json")):
        rows = json.loads(path.read_text())["rows"]
        samples = [r["sample"] for r in rows]
        assert samples == list(range(samples[0], samples[0] + 3)) and samples[0] % 3 == 0  # a whole chunk
        assert rows == [expected[s] for s in samples]  # as launched without the interruption, bit for bit
    result = run_study(study, N_MIXED, 11, out, workers=1, chunk_size=3, resume=True, progress=None,
                       figures=False)
    assert result.rows == reference.rows


def test_ctrl_c_in_process_stops_at_a_whole_chunk_and_resume_gives_the_same_table(serial_mixed, tmp_path):
    # The signal lands inside a launch most of the time (the launches are where the time goes); before the
    # fix the KeyboardInterrupt raised there became an integrator failure and the study carried on.
    reference, _ = serial_mixed
    _interrupted_then_resumed(load_study(MIXED_STUDY), reference, tmp_path, 0.02)


@pytest.mark.slow
@pytest.mark.parametrize("delay_s", [0.0, 0.01, 0.03, 0.06, 0.1])
def test_ctrl_c_in_process_at_any_moment(serial_mixed, tmp_path, delay_s):
    reference, _ = serial_mixed
    _interrupted_then_resumed(load_study(MIXED_STUDY), reference, tmp_path, delay_s)


def test_deferred_interrupt_waits_for_check_and_a_second_one_is_immediate():
    from catapult.studies.engine import DeferredInterrupt

    # signal.raise_signal runs the installed Python handler before it returns (a synchronous reference).
    with DeferredInterrupt() as held:
        signal.raise_signal(signal.SIGINT)
        assert held.pending
        with pytest.raises(KeyboardInterrupt):
            held.check()
        assert not held.pending
        held.check()  # nothing pending: nothing raised
        signal.raise_signal(signal.SIGINT)
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGINT)  # the second one goes to the previous handler at once
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_outputs_constant_to_round_off_get_no_sensitivities_nor_figures(tmp_path):
    # A commanded constant acceleration releases at sqrt(2 a L) and peaks at a / g whatever the UAV's centre of
    # mass and the cart's mass (the paper's section 8 launch): those outputs vary by integration noise only,
    # while the minimum gap depends on both inputs. Before, the noise got rank correlations (rho = -0.5) and
    # an empty histogram panel.
    from catapult.studies.plots import distributions_figure

    study = load_study({"uncertainty": {
        "uav.cg_x_m": {"distribution": "truncated_normal", "sd": 0.005, "lower": -0.01, "upper": 0.01},
        "cart.mass_kg": {"distribution": "uniform", "relative_half_width": 0.05}}})
    result = run_study(study, 8, 1, tmp_path, sampling="lhs", workers=1, progress=None, figures=False)
    stats_ = json.loads((tmp_path / "statistics.json").read_text())
    for name in ("release_speed_mps", "peak_accel_g"):
        entry = stats_["outputs"][name]
        assert entry["constant"] and name in stats_["constant_outputs"] and name not in stats_["spearman"]
        assert entry["sd"] <= entry["round_off_sd"] == pytest.approx(1e-8 * abs(entry["mean"]) + 1e-10)
    assert not stats_["outputs"]["min_gap_m"]["constant"] and "min_gap_m" in stats_["spearman"]
    assert stats_["round_off"] == {"rule": "sd <= rtol |mean| + atol", "rtol": 1e-8, "atol": 1e-10}
    figure = distributions_figure(result.rows, stats_)
    assert [ax.get_xlabel() for ax in figure.axes] == ["smallest gap over the run [mm]"] * 2


def test_every_margin_of_the_summary_is_a_study_output_and_can_be_required(tmp_path):
    # Reference: simulate_launch of the same sampled configuration, run directly; the summary's keys
    # (SUMMARY_KEYS) but the contact record, overrun (both in outcome), the integrator's name, and the model with
    # the two-body model's own keys (None for the rigid model a study runs) are columns.
    from catapult.model.parameters import with_values
    from catapult.simulate import simulate_launch
    from catapult.simulate.result import SUMMARY_KEYS, TWO_BODY_KEYS
    from catapult.studies.statistics import NUMERIC_OUTPUTS

    assert set(SUMMARY_KEYS) - {"contact", "overrun", "integrator", "model", *TWO_BODY_KEYS} <= set(OUTPUT_COLUMNS)
    study = load_study({"uncertainty": {"cart.mass_kg": {"distribution": "uniform", "relative_half_width": 0.05}},
                        "requirements": {"min_clearance_m": 1.0, "max_uav_peak_accel_g": 100.0}})
    result = run_study(study, 2, 4, tmp_path, workers=1, progress=None, figures=False)
    for row in result.rows:
        direct = simulate_launch(with_values(study.config, {"cart.mass_kg": row["cart.mass_kg"]})).summary
        for key in set(SUMMARY_KEYS) & set(NUMERIC_OUTPUTS):
            assert row[key] == direct[key], key
        assert 0.0 < row["min_clearance_m"] < 1.0
        assert row["failures"].split(";") == ["min_clearance_m"]  # 1 m is never met, 100 g never exceeded
    assert result.statistics["outputs"]["min_clearance_m"]["n"] == 2
