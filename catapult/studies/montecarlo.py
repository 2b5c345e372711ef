"""Monte Carlo launches: N launches of one profile over sampled parameters, on Dask or in-process.

Quick start::

    from catapult.studies import load_study, run_study
    study = load_study("uncertainty.toml")            # [uncertainty], optional [requirements] and config
    result = run_study(study, samples=200, seed=1, out="out/mc", sampling="lhs")
    result.statistics["failure"]["any"]               # count, probability, Wilson 95 % interval

How a study runs:

1. The whole design is built here, before any launch (:func:`catapult.studies.sampling.unit_design`, mapped
   through each field's inverse CDF): workers receive parameter values, never seeds, so the table does not
   depend on how the work is split.
2. The samples not yet on disk are cut into contiguous chunks of sample indices, one task each
   (:func:`run_chunk`: many launches per task, so that scheduling costs little). A chunk's rows are written
   atomically to ``DIR/chunks/`` as soon as it finishes; ``resume=True`` reads them back and computes only
   the missing samples. Ctrl-C in-process waits for the launch in progress, then drops its unfinished chunk
   (:class:`catapult.studies.engine.DeferredInterrupt`), so only whole chunks are ever on disk.
3. Engine: in-process for ``workers=1`` or tiny studies; a local ``dask.distributed`` cluster (one
   single-threaded worker process per core, BLAS limited to one thread) started and stopped here; or an
   existing scheduler (``scheduler="tcp://HOST:PORT"``, or ``CATAPULT_DASK_SCHEDULER``). A worker that dies
   mid-task has its task re-run elsewhere by the scheduler; rows are keyed by sample index, so the final
   table holds every sample exactly once.
4. A failing sample is an outcome, never a crash: parameters the schema refuses (``invalid_parameters``),
   a catapult rejected before integrating (``input_rejected``: cannot levitate, cannot brake), an
   integrator failure (``simulation_error``), a launch that ends badly (``rail_contact``, ``overrun``,
   ``no_release``, ...), any other refusal of the toolkit (``error``) and each violated requirement are
   recorded with their reason.
5. ``samples.csv`` (``sample``, the uncertain fields, then :data:`OUTPUT_COLUMNS`), ``statistics.json``
   (:mod:`catapult.studies.statistics`) and the figures (:mod:`catapult.studies.plots`) are assembled at
   the end.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from catapult.contract.atomic import write_bytes_atomic, write_text_atomic
from catapult.contract.model import STATE
from catapult.errors import CatapultError
from catapult.model.parameters import ConfigError, config_from_dict, config_to_dict, with_values
from catapult.model.profiles import CONSTANT_PROFILE, ProfileError, ProfileTable, load_profile
from catapult.studies.controlled import ControllerChoice, StudyControl, prepare_control
from catapult.studies.engine import SCHEDULER_ENV, DeferredInterrupt, check_scheduler, check_workers, dask_client
from catapult.studies.sampling import Sampling, unit_design
from catapult.studies.uncertainty import Requirements, Study, UncertaintyError

__all__ = [
    "FORMAT",
    "MAX_SAMPLES",
    "OUTPUT_COLUMNS",
    "SCHEDULER_ENV",
    "StudyError",
    "StudyResult",
    "design_values",
    "run_chunk",
    "run_study",
]

#: Format tag of the study manifest ``DIR/study.json``.
FORMAT = "catapult-montecarlo/2"
#: Per-sample output columns, in order (after ``sample`` and the uncertain fields): the outcome, then every
#: scalar of the launch's summary (:data:`catapult.simulate.result.SUMMARY_KEYS`: each margin it reports, gaps,
#: clearance, loads, can be a requirement) but the contact record and ``overrun`` (both told by ``outcome``),
#: the integrator's name, and the model with the two-body model's own keys (a study runs the rigid model, for
#: which they are None: ``catapult.simulate.result.TWO_BODY_KEYS``).
OUTPUT_COLUMNS: tuple[str, ...] = (
    "status",                # "ok" or the first failure mode
    "failures",              # every failure mode, ";"-separated ("" when none)
    "reason",                # the message of an error, or of the first failure
    "released",
    "outcome",               # the cart's ending (LaunchOutcome) when the launch ran
    "uav_outcome",
    "release_speed_mps",
    "release_time_s",
    "release_position_m",
    "min_gap_m",
    "min_gap_container",
    "min_gap_position_m",    # x_f of the cart when its smallest gap occurred [m]
    "min_gap_time_s",
    "min_clearance_m",       # the UAV's underside above the cart's deck after the release, smallest [m]
    "peak_accel_g",
    "uav_peak_accel_g",
    "pitch_at_release_rad",
    "uav_pitch_at_release_rad",
    "uav_airspeed_at_release_mps",
    "uav_height_gain_1s_m",
    "cart_stop_position_m",
    "cart_stop_time_s",
    "max_thrust_N",
    "thrust_saturated",
    "hook_peak_force_N",     # the largest force the hook carries while attached [N]
    "release_speed_error_mps",   # against the nominal launch's release speed with a controller choice
    "thrust_margin_used",
    "controller_max_compute_s",
    "controller_deadline_misses",
    "controller_failures",
)
#: Samples below which a local study runs in-process (a cluster's start-up costs about 2 s).
SERIAL_BELOW = 16
#: Largest number of launches per task.
MAX_CHUNK = 50
#: Largest study: every row is held in memory (about 1.3 kB a sample with three fields, measured with
#: tracemalloc), so 10^6 samples take about 1.3 GB before the table and statistics are assembled.
MAX_SAMPLES = 1_000_000


class StudyError(UncertaintyError):
    """A study that cannot start or resume (an output folder holding another study, an unreachable scheduler)."""


def _finite(value: Any) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _min_gap_where(result: Any) -> tuple[float | None, float | None]:
    series = [s for s in (result.attached, result.cart) if s is not None]
    t = np.concatenate([s.t for s in series])
    x = np.concatenate([s.x[:, STATE.index("x_f")] for s in series])
    gaps = np.vstack([s.gaps for s in series])
    row = int(np.argmin(gaps)) // gaps.shape[1]
    return float(x[row]), float(t[row])


def _launch_row(config_data: Mapping[str, Any], values: Mapping[str, float], profile: Any,
                requirements: Requirements, integrator: str | None, control: StudyControl | None = None,
                index: int = 0) -> dict[str, Any]:
    """One sample: build its configuration, simulate it (open loop or under the study's controller), classify
    the outcome."""
    from catapult.simulate import InputRejected, SimulationError, simulate_launch

    row: dict[str, Any] = dict.fromkeys(OUTPUT_COLUMNS)
    try:
        config = with_values(config_from_dict(config_data), values)
    except ConfigError as exc:
        return {**row, "status": "invalid_parameters", "failures": "invalid_parameters", "reason": str(exc)}
    try:
        if control is None:
            result = simulate_launch(config, profile, integrator=integrator)
        else:
            controller = control.controller(index, config)
            result = simulate_launch(config, control.profile, integrator=integrator, controller=controller)
        summary = result.summary
    except InputRejected as exc:
        return {**row, "status": "input_rejected", "failures": "input_rejected", "reason": str(exc)}
    except (SimulationError, ProfileError) as exc:
        return {**row, "status": "simulation_error", "failures": "simulation_error", "reason": str(exc)}
    except CatapultError as exc:  # any other refusal of the toolkit is this sample's outcome too
        return {**row, "status": "error", "failures": "error", "reason": f"{type(exc).__name__}: {exc}"}
    for key in OUTPUT_COLUMNS:
        if key in summary:
            row[key] = _finite(summary[key])
    row["min_gap_position_m"], row["min_gap_time_s"] = _min_gap_where(result)
    if control is not None and summary["release_speed_mps"] is not None:
        row["release_speed_error_mps"] = summary["release_speed_mps"] - control.target_speed_mps
    failures: list[str] = []
    reasons: list[str] = []
    if summary["outcome"] != "stopped":
        failures.append(summary["outcome"])
        reasons.append(result.contact.report() if result.contact is not None else f"the cart's run ended: "
                       f"{summary['outcome']}")
    if not summary["released"]:
        failures.append("no_release")
        reasons.append("the UAV was never released")
    elif summary["uav_outcome"] not in (None, "flying"):
        failures.append(f"uav_{summary['uav_outcome']}")
        reasons.append(f"the UAV's free flight ended: {summary['uav_outcome']}")
    for name in requirements.violations(row):
        failures.append(name)
        reasons.append(f"requirement {name} = {getattr(requirements, name):g} not met")
    row["status"] = failures[0] if failures else "ok"
    row["failures"] = ";".join(failures)
    row["reason"] = reasons[0] if reasons else ""
    return row


def run_chunk(config_data: Mapping[str, Any], fields: Sequence[str], indices: Sequence[int],
              values: Sequence[Sequence[float]], profile: ProfileTable | None = None,
              requirements: Mapping[str, float] | None = None, integrator: str | None = None,
              after_each: Callable[[], None] | None = None, control: StudyControl | None = None
              ) -> list[dict[str, Any]]:
    """Launch a contiguous chunk of samples (the unit of work of a task); never raises for a bad sample.

    Parameters
    ----------
    config_data : mapping
        The nominal configuration as ``{group: {key: value}}`` (:func:`catapult.model.parameters.config_to_dict`).
    fields : sequence of str
        The uncertain fields ``"group.key"``.
    indices : sequence of int
        The samples' indices.
    values : sequence of sequence of float
        One row of field values per sample, in ``fields`` order.
    profile : ProfileTable, optional
        The motor profile; the constant acceleration ``launch.acceleration_mps2`` when None.
    requirements : mapping, optional
        :meth:`Requirements.describe` of the study.
    integrator : str, optional
        The integrator (``cvodes`` by default).
    after_each : callable, optional
        Called after every sample; an exception it raises (the in-process study's deferred Ctrl-C,
        :meth:`catapult.studies.engine.DeferredInterrupt.check`) abandons the chunk, whose rows are then lost.
    control : StudyControl, optional
        Open loop on the nominal thrust table or the LQR (:mod:`catapult.studies.controlled`); ``profile`` is
        then unused.

    Returns
    -------
    list of dict
        One row per sample: ``sample``, the fields, then :data:`OUTPUT_COLUMNS`.
    """
    req = Requirements(**(requirements or {}))
    rows = []
    for index, sample in zip(indices, values, strict=True):
        given = {name: float(v) for name, v in zip(fields, sample, strict=True)}
        rows.append({"sample": int(index), **given,
                     **_launch_row(config_data, given, profile, req, integrator, control, int(index))})
        if after_each is not None:
            after_each()
    return rows


def design_values(study: Study, samples: int, seed: int, sampling: Sampling | str = Sampling.RANDOM) -> np.ndarray:
    """The ``(samples, fields)`` parameter values of a study (the design mapped through each field's inverse CDF).

    Parameters
    ----------
    study : Study
        The uncertain fields.
    samples : int
        Number of samples.
    seed : int
        The study's seed.
    sampling : Sampling or str
        ``random``, ``lhs`` or ``sobol``.
    """
    unit = study.correlate(unit_design(samples, len(study.uncertain), seed, sampling))
    return np.column_stack([u.ppf(unit[:, j]) for j, u in enumerate(study.uncertain)])


@dataclass
class StudyResult:
    """The outcome of a Monte Carlo study.

    Attributes
    ----------
    rows : list of dict
        One row per sample, ordered by ``sample``: the index, the fields, then :data:`OUTPUT_COLUMNS`.
    fields : tuple of str
        The uncertain fields.
    computed : int
        Samples launched by this call (the others were read back with ``resume``).
    statistics : dict
        :func:`catapult.studies.statistics.summarize` of the rows.
    written : list of pathlib.Path
        Files written into the output folder.
    engine : str
        ``serial``, ``local:K`` (a local cluster of K workers) or the scheduler's address.
    elapsed_s : float
        Wall time of the launches [s].
    """

    rows: list[dict[str, Any]]
    fields: tuple[str, ...]
    computed: int
    statistics: dict[str, Any]
    written: list[Path] = field(default_factory=list)
    engine: str = "serial"
    elapsed_s: float = 0.0

    def column(self, name: str) -> np.ndarray:
        """One column as a float array (NaN where missing), or as an object array for text columns.

        Parameters
        ----------
        name : str
            ``sample``, a field, or one of :data:`OUTPUT_COLUMNS`.
        """
        values = [r[name] for r in self.rows]
        if all(v is None or (isinstance(v, int | float) and not isinstance(v, bool)) for v in values):
            return np.array([np.nan if v is None else v for v in values], dtype=float)
        return np.array(values, dtype=object)


class _Progress:
    """Completed samples, rate, ETA and failures so far, on stderr (silent when ``stream`` is None)."""

    def __init__(self, total: int, done: int, stream: TextIO | None) -> None:
        self.total, self.done, self.stream = total, done, stream
        self.new = self.failures = 0
        self.start = self.last = time.perf_counter()

    def update(self, rows: Sequence[Mapping[str, Any]]) -> None:
        self.new += len(rows)
        self.failures += sum(r["status"] != "ok" for r in rows)
        now = time.perf_counter()
        if self.stream is None or (now - self.last < 1.0 and self.done + self.new < self.total):
            return
        self.last = now
        rate = self.new / max(now - self.start, 1e-9)
        eta = (self.total - self.done - self.new) / rate if rate > 0 else math.inf
        print(f"montecarlo: {self.done + self.new}/{self.total} samples, {rate:.1f}/s, ETA {eta:.0f} s, "
              f"{self.failures} failures so far", file=self.stream, flush=True)


def _manifest(study: Study, samples: int, seed: int, sampling: Sampling, profile: ProfileTable | None,
              integrator: str | None) -> dict[str, Any]:
    return {"format": FORMAT, "samples": samples, "seed": seed, "sampling": sampling.value,
            "fields": list(study.fields), "uncertainty": [u.describe() for u in study.uncertain],
            "correlation": None if study.correlation is None else [list(r) for r in study.correlation],
            "requirements": study.requirements.describe(), "config": config_to_dict(study.config),
            "profile": None if profile is None else repr(profile), "integrator": integrator}


def _read_chunks(folder: Path) -> dict[int, dict[str, Any]]:
    rows: dict[int, dict[str, Any]] = {}
    for path in sorted(folder.glob("samples_*.json")):
        for row in json.loads(path.read_text())["rows"]:
            rows[int(row["sample"])] = row
    return rows


def _chunks(missing: Sequence[int], size: int) -> Iterator[list[int]]:
    """Contiguous runs of ``missing`` cut into pieces of at most ``size``."""
    run: list[int] = []
    for i in missing:
        if run and (i != run[-1] + 1 or len(run) == size):
            yield run
            run = []
        run.append(i)
    if run:
        yield run


def _write_chunk(folder: Path, rows: list[dict[str, Any]]) -> None:
    first, last = rows[0]["sample"], rows[-1]["sample"]
    write_text_atomic(folder / f"samples_{first:09d}-{last:09d}.json",
                      json.dumps({"format": FORMAT, "rows": rows}, allow_nan=False))


def _csv_text(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        writer.writerow(["" if r[c] is None else r[c] for c in columns])
    return buffer.getvalue()


def _pyarrow() -> tuple[Any, Any]:
    """``pyarrow`` and ``pyarrow.parquet``, or the refusal of ``--parquet`` when pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise StudyError("--parquet: pyarrow is not installed (pip install pyarrow), or leave out --parquet: "
                         "samples.csv holds the same table", field="--parquet") from exc
    return pa, pq


def _write_parquet(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    pa, pq = _pyarrow()
    table = pa.Table.from_pylist([{c: r[c] for c in columns} for r in rows])
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    write_bytes_atomic(path, sink.getvalue().to_pybytes())


def run_study(
    study: Study,
    samples: int,
    seed: int,
    out: str | os.PathLike[str],
    *,
    sampling: Sampling | str = Sampling.RANDOM,
    profile: ProfileTable | str | os.PathLike[str] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    chunk_size: int | None = None,
    integrator: str | None = None,
    progress: TextIO | bool | None = True,
    figures: bool = True,
    parquet: bool = False,
    on_chunk: Callable[[list[dict[str, Any]]], None] | None = None,
    prepare: Callable[[], None] | None = None,
    controller: ControllerChoice | str | None = None,
) -> StudyResult:
    """Run a Monte Carlo study of launches and write its table, statistics and figures into ``out``.

    Parameters
    ----------
    study : Study
        The nominal catapult, its uncertain fields and requirements (:func:`~catapult.studies.load_study`).
    samples : int
        Number of launches N (>= 1).
    seed : int
        The study's seed (>= 0): the same seed gives the same table with any engine.
    out : path-like
        Output folder: ``study.json``, ``chunks/``, ``samples.csv``, ``statistics.json``, figures.
    sampling : Sampling or str
        ``random`` (default), ``lhs`` or ``sobol``.
    profile : ProfileTable or path, optional
        The motor profile (a ``catapult-profile/1`` file, such as the optimiser writes); the constant
        acceleration ``launch.acceleration_mps2`` when None or ``"constant"``.
    workers : int, optional
        Local worker processes (default: one per core, and in-process below :data:`SERIAL_BELOW` samples;
        1 runs in-process). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of an existing Dask scheduler; default ``$CATAPULT_DASK_SCHEDULER`` when set.
    resume : bool
        Read back the chunks already in ``out`` and launch only the missing samples.
    chunk_size : int, optional
        Launches per task (default: about four tasks per worker, at most :data:`MAX_CHUNK`).
    integrator : str, optional
        Integrator of every launch (``cvodes`` by default).
    progress : text stream, bool or None
        Where progress lines go: True (default) for the current ``sys.stderr``, a stream, or None/False for
        silence.
    figures : bool
        Write the figures.
    parquet : bool
        Also write ``samples.parquet`` (needs pyarrow).
    on_chunk : callable, optional
        Called with each finished chunk's rows after they are on disk.
    prepare : callable, optional
        Called once every input is validated (the scheduler reached), before the first file is written: the
        command line writes its run marker there.
    controller : ControllerChoice or str, optional
        ``none``: every launch flies the nominal launch's thrust table open loop; ``lqr``: the LQR designed about
        the nominal launch flies it (:mod:`catapult.studies.controlled`); both report
        ``release_speed_error_mps`` against the nominal release speed. Default: the profile as given (an
        acceleration command met by inverting each sample's own model).

    Returns
    -------
    StudyResult

    Raises
    ------
    StudyError
        Bad N (or above :data:`MAX_SAMPLES`), seed, workers or chunk size; an output folder that holds results
        of another study (or any results, without ``resume``); pyarrow missing with ``parquet``. All of them
        before anything is written.
    catapult.studies.engine.EngineError
        Workers above :func:`~catapult.studies.engine.max_workers`; a malformed scheduler address, or one whose
        port does not answer (before anything is written).
    catapult.model.profiles.ProfileError
        On an unreadable profile file.
    """
    from catapult.studies import plots, statistics

    kind = Sampling(sampling)
    for name, value, least in (("--samples", samples, 1), ("--seed", seed, 0), ("--workers", workers, 1),
                               ("--chunk-size", chunk_size, 1)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < least):
            raise StudyError(f"{name} = {value!r}: expected an integer >= {least}", field=name)
    if samples > MAX_SAMPLES:
        raise StudyError(f"--samples = {samples}: expected at most {MAX_SAMPLES} (the table is held in memory, "
                         "about 1.3 kB a sample; split a larger study by seed)", field="--samples")
    check_workers(workers)
    if parquet:
        _pyarrow()
    if isinstance(profile, str) and profile == CONSTANT_PROFILE:
        profile = None
    table_profile = load_profile(profile) if isinstance(profile, str | os.PathLike) else profile
    scheduler = scheduler or None
    if scheduler is not None:
        check_scheduler(scheduler)  # reachable before anything is written
    elif os.environ.get(SCHEDULER_ENV):
        scheduler = check_scheduler(os.environ[SCHEDULER_ENV], f"${SCHEDULER_ENV}")
    if kind is Sampling.SALTELLI and study.correlation is not None:
        raise StudyError("--sampling saltelli: Sobol' indices assume independent inputs; remove the correlations "
                         "or choose another design", field="--sampling")
    try:
        values = design_values(study, samples, seed, kind)
    except ValueError as exc:
        raise StudyError(f"--samples = {samples}: {exc}", field="--samples") from None
    except ImportError as exc:
        raise StudyError("--sampling saltelli: SALib is not installed (pip install SALib)",
                         field="--sampling") from exc
    out_dir = Path(out)
    chunk_dir = out_dir / "chunks"
    control = None if controller is None else prepare_control(controller, study.config, table_profile)
    manifest = _manifest(study, samples, seed, kind, table_profile, integrator)
    manifest["controller"] = None if control is None else control.choice.value
    manifest_path = out_dir / "study.json"
    if manifest_path.exists() and any(chunk_dir.glob("samples_*.json")):
        old = json.loads(manifest_path.read_text())
        if not resume:
            raise StudyError(f"--out {out_dir}: already holds a study; pass --resume to complete it, or choose "
                             "another folder", field="--out")
        if old != manifest:
            differ = sorted(k for k in manifest if old.get(k) != manifest[k])
            raise StudyError(f"--resume: the study in {out_dir} differs in {', '.join(differ)}; resume it with the "
                             "same options, or choose another folder", field="--resume")
    if prepare is not None:
        prepare()
    write_text_atomic(manifest_path, json.dumps(manifest, indent=1, allow_nan=False) + "\n")
    chunk_dir.mkdir(parents=True, exist_ok=True)

    fields = study.fields
    done = {i: r for i, r in _read_chunks(chunk_dir).items() if i < samples} if resume else {}
    missing = [i for i in range(samples) if i not in done]
    config_data = config_to_dict(study.config)
    requirements = study.requirements.describe()
    cores = workers or os.cpu_count() or 1
    serial = scheduler is None and (cores == 1 or (workers is None and len(missing) < SERIAL_BELOW))
    size = chunk_size or max(1, min(MAX_CHUNK, math.ceil(len(missing) / (4 * (1 if serial else cores)))))
    chunks = list(_chunks(missing, size))
    stream = sys.stderr if progress is True else (progress or None)
    report = _Progress(samples, len(done), stream)

    def finished(rows: list[dict[str, Any]]) -> None:
        _write_chunk(chunk_dir, rows)
        for r in rows:
            done[r["sample"]] = r
        report.update(rows)
        if on_chunk is not None:
            on_chunk(rows)

    def args(chunk: list[int]) -> tuple[Any, ...]:
        return (config_data, fields, chunk, values[chunk].tolist(), table_profile, requirements, integrator, None,
                control)

    start = time.perf_counter()
    engine = "serial"
    if chunks and serial:
        # Ctrl-C waits for the sample in progress (inside CasADi it would become an integrator failure), then
        # abandons its chunk: only whole chunks reach the disk.
        with DeferredInterrupt() as interrupt:
            for chunk in chunks:
                finished(run_chunk(*args(chunk)[:7], after_each=interrupt.check, control=control))
        interrupt.check()  # one that came while the last chunk was written
    elif chunks:
        from distributed import as_completed

        with dask_client(cores, scheduler) as (client, engine):
            token = hashlib.sha256(json.dumps(manifest, sort_keys=True).encode()).hexdigest()[:12]
            futures = [client.submit(run_chunk, *args(c), key=f"catapult-montecarlo-{token}-{c[0]}-{c[-1]}",
                                     pure=False, retries=3) for c in chunks]
            # Ctrl-C waits for the next finished chunk (interrupting distributed's own waiting leaves its event
            # loop half-cancelled, with tracebacks on stderr), which is written; the others are cancelled.
            with DeferredInterrupt() as interrupt:
                for future in as_completed(futures):
                    finished(future.result())
                    if interrupt.pending:
                        client.cancel(futures)
                        break
            interrupt.check()
    elapsed = time.perf_counter() - start

    rows = [done[i] for i in range(samples)]
    columns = ["sample", *fields, *OUTPUT_COLUMNS]
    written = [manifest_path, out_dir / "samples.csv"]
    write_text_atomic(written[-1], _csv_text(rows, columns))
    if parquet:
        written.append(out_dir / "samples.parquet")
        _write_parquet(written[-1], rows, columns)
    stats = statistics.summarize(rows, fields, study, sampling=kind)
    stats["study"] = {"samples": samples, "seed": seed, "sampling": kind.value, "engine": engine,
                      "computed": len(missing), "elapsed_s": elapsed}
    written.append(out_dir / "statistics.json")
    write_text_atomic(written[-1], json.dumps(stats, indent=1, allow_nan=False) + "\n")
    if figures:
        written += plots.save_figures(rows, fields, stats, out_dir)
    return StudyResult(rows, fields, len(missing), stats, written, engine, elapsed)
