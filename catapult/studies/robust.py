"""The robust profile's scenarios drawn from an ``[uncertainty]`` table, and its verification on fresh samples.

:func:`draw_scenarios` draws the K scenarios of :func:`catapult.optimal_control.robust.solve_robust` with the Monte
Carlo's own sampler (:func:`~catapult.studies.montecarlo.design_values`: the same design, the same inverse CDFs,
the same correlations): the nominal configuration first, then the first ``K - 1`` samples of the study with that
seed. :func:`verify_robust` flies the robust command open loop (:func:`catapult.simulate.simulate_launch` with the
profile table, through :func:`~catapult.studies.montecarlo.run_study`) on fresh samples (another seed), each launch
with its own sampled parameters (``motor.force_factor``, the UAV's thrust, ...) and the release when its speed
reaches the target (the release the profile is planned for,
:func:`catapult.optimal_control.robust.robust_verification_config`), each launch that released before the end of
the powered section flown again with the section ending at its release, so that the cart brakes there (the same
attached flight; as ``verify()`` flies a plan that releases early), and counts the launches that violate a bound
of the problem beyond :data:`~catapult.optimal_control.result.VERIFIED_TOLERANCE`: rail contact or any failed
outcome, no release within the powered section (the target not reached), the smallest gap below ``min_gap_m``, the
UAV's peak acceleration above its limit, the hook's peak force above its limit. The UAV's free flight after the
release (``uav_outcome``: onto the cart's deck, down) is no bound of the problem, which ends at the release; those
launches are counted apart (:attr:`RobustCheck.uav_failures`), never hidden. :func:`robust_lqr` designs the
position-scheduled LQR (:func:`catapult.control.design_lqr`) about the robust command's nominal launch.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from catapult.contract.model import STANDARD_GRAVITY_MPS2
from catapult.contract.schema import ReleaseMode
from catapult.model.parameters import CatapultConfig, config_to_dict, with_values
from catapult.optimal_control.result import VERIFIED_TOLERANCE
from catapult.optimal_control.robust import RobustLaunch, robust_verification_config
from catapult.studies.engine import dask_client
from catapult.studies.montecarlo import MAX_CHUNK, SERIAL_BELOW, design_values, run_chunk, run_study
from catapult.studies.sampling import Sampling
from catapult.studies.statistics import wilson_interval
from catapult.studies.uncertainty import Study, UncertaintyError

__all__ = ["DEFAULT_RISK", "RobustCheck", "draw_scenarios", "robust_lqr", "verify_robust"]

#: Default accepted share of launches violating a bound in the verification: 1/6, the scenario approach's
#: estimate for the default K = 5 (:data:`catapult.optimal_control.robust.DEFAULT_SCENARIOS`).
DEFAULT_RISK = 1.0 / 6.0


def draw_scenarios(study: Study, K: int, seed: int = 0, sampling: Sampling | str = Sampling.RANDOM
                   ) -> tuple[CatapultConfig, ...]:
    """The nominal configuration and ``K - 1`` samples of the study's ``[uncertainty]`` table.

    Parameters
    ----------
    study : Study
        The nominal catapult and its uncertain fields (:func:`~catapult.studies.load_study`).
    K : int
        Number of scenarios (>= 1), the nominal included.
    seed : int
        The design's seed (:func:`~catapult.studies.montecarlo.design_values`).
    sampling : Sampling or str
        ``random`` (default), ``lhs`` or ``sobol``.

    Raises
    ------
    UncertaintyError
        ``K`` below 1 or not an integer (field ``scenarios``), a study without uncertain fields (field
        ``uncertainty``), a sample the schema refuses (naming its field).
    """
    if isinstance(K, bool) or not isinstance(K, int | np.integer) or K < 1:
        raise UncertaintyError(f"scenarios = {K!r}: expected an integer K >= 1 (the nominal and K - 1 samples)",
                               field="scenarios")
    if not study.uncertain:
        raise UncertaintyError("uncertainty: the table has no uncertain field to draw scenarios from",
                               field="uncertainty")
    if K == 1:
        return (study.config,)
    values = design_values(study, int(K) - 1, seed, sampling)
    return (study.config, *(with_values(study.config, dict(zip(study.fields, (float(v) for v in row), strict=True)))
                            for row in values))


@dataclass(frozen=True)
class RobustCheck:
    """The robust command flown open loop on fresh samples.

    Attributes
    ----------
    samples : int
        Launches flown.
    seed : int
        Their design's seed.
    violations : int
        Launches that broke at least one bound (see the module docstring).
    by_bound : dict of str to int
        Launches breaking each bound (``outcome``, ``release``, ``min_gap``, ``uav_accel``, ``hook_force``).
    rate : float
        ``violations / samples``.
    interval : tuple of float
        Wilson 95 % interval of the violation probability.
    risk : float
        The accepted probability.
    uav_failures : dict of str to int
        Launches whose UAV's free flight failed after the release, by ``uav_outcome`` (not a bound of the
        problem: the release ends it).
    rows : list of dict
        The study's rows (:data:`~catapult.studies.montecarlo.OUTPUT_COLUMNS`), each with ``robust_violations``.
    """

    samples: int
    seed: int
    violations: int
    by_bound: dict[str, int]
    rate: float
    interval: tuple[float, float]
    risk: float
    uav_failures: dict[str, int]
    rows: list[dict[str, Any]]

    @property
    def passed(self) -> bool:
        """Whether the launches violating a bound are no more than the risk allows (``rate <= risk``)."""
        return self.rate <= self.risk

    def summary(self) -> dict[str, Any]:
        """Plain data for the CLI's JSON."""
        return {"samples": self.samples, "seed": self.seed, "violations": self.violations,
                "by_bound": dict(self.by_bound), "rate": self.rate, "wilson_ci95": list(self.interval),
                "risk": self.risk, "passed": self.passed, "uav_failures": dict(self.uav_failures)}


def _violated(row: dict[str, Any], robust: RobustLaunch, tolerance: float) -> list[str]:
    """The bounds one launch breaks."""
    lim = robust.launches[0].problem.limits()
    config = robust.problem.config
    out = []
    if row["status"] in ("invalid_parameters", "input_rejected", "simulation_error", "error") \
            or row["outcome"] != "stopped":
        out.append("outcome")
    speed = row["release_speed_mps"]
    if not row["released"] or speed is None or speed < lim.target_speed_mps - lim.speed_tolerance_mps - 1e-6 \
            or row["release_position_m"] is None or row["release_position_m"] > config.track.powered_length_m:
        out.append("release")
    uav_g = row["uav_peak_accel_g"]
    checks = (("min_gap", row["min_gap_m"], lim.min_gap_m, -1.0),
              ("uav_accel", None if uav_g is None else uav_g * STANDARD_GRAVITY_MPS2, lim.max_uav_accel_mps2, 1.0),
              ("hook_force", row["hook_peak_force_N"], lim.max_hook_force_N, 1.0))
    for name, value, bound, sign in checks:
        if value is None or sign * (value - bound) > tolerance * abs(bound):
            out.append(name)
    return out


def _braked_at_release(first: list[dict[str, Any]], study: Study, table: Any, workers: int | None
                       ) -> list[dict[str, Any]]:
    """Every launch that released before the end of the powered section flown again with the section ending at
    its release, so that the brake engages there (as :meth:`~catapult.optimal_control.result.OptimalLaunch.verify`
    flies a plan that releases early); the attached phase is the same flight. The others keep their first row."""
    length = study.config.track.powered_length_m
    again = [r for r in first if r["released"] and r["release_position_m"] is not None
             and r["release_position_m"] < length]
    if not again:
        return first
    fields = (*study.fields, "track.powered_length_m", "track.braking_length_m")
    braking = study.config.track.braking_length_m
    values = [[*(r[f] for f in study.fields), r["release_position_m"], braking + length - r["release_position_m"]]
              for r in again]
    config = config_to_dict(with_values(study.config, {"launch.release": ReleaseMode.END_OF_POWERED.value}))
    indices = [r["sample"] for r in again]
    cores = workers or os.cpu_count() or 1
    if cores == 1 or len(again) < SERIAL_BELOW:
        rows = run_chunk(config, fields, indices, values, table)
    else:
        size = max(1, min(MAX_CHUNK, math.ceil(len(again) / (4 * cores))))
        with dask_client(cores) as (client, _):
            futures = [client.submit(run_chunk, config, fields, indices[i:i + size], values[i:i + size], table,
                                     pure=False, retries=3) for i in range(0, len(again), size)]
            rows = [row for future in futures for row in future.result()]
    by_sample = {r["sample"]: r for r in first}
    for row in rows:
        by_sample[row["sample"]] = row
    return [by_sample[r["sample"]] for r in first]


def verify_robust(robust: RobustLaunch, study: Study, samples: int = 1000, seed: int = 1, *,
                  risk: float = DEFAULT_RISK, tolerance: float = VERIFIED_TOLERANCE, workers: int | None = None,
                  sampling: Sampling | str = Sampling.RANDOM, progress: Any = False) -> RobustCheck:
    """Fly the robust command open loop on ``samples`` fresh samples of ``study`` and count the violations.

    Parameters
    ----------
    robust : RobustLaunch
        The robust profile (:func:`catapult.optimal_control.robust.solve_robust`).
    study : Study
        The uncertain fields (the scenarios' study: its configuration must be the robust problem's).
    samples : int
        Launches (1,000 for the documented verification).
    seed : int
        The samples' seed: another than the scenarios' so that they are fresh.
    risk : float
        The accepted probability of a launch violating a bound, in (0, 1).
    tolerance : float
        Relative tolerance of the bounds (the verified tolerance of the single-scenario optimum).
    workers : int, optional
        The study's workers (:func:`~catapult.studies.montecarlo.run_study`).
    sampling : Sampling or str
        The samples' design.
    progress : file or bool
        The study's progress lines (none by default).

    Raises
    ------
    UncertaintyError
        A risk outside (0, 1) (field ``risk``).
    """
    if isinstance(risk, bool) or not isinstance(risk, int | float) or not 0.0 < risk < 1.0:
        raise UncertaintyError(f"risk = {risk!r}: expected a probability in (0, 1)", field="risk")
    flown = replace(study, config=robust_verification_config(study.config, robust.problem.target))
    table = robust.profile_table()
    with tempfile.TemporaryDirectory(prefix="catapult-robust-") as folder:
        first = run_study(flown, samples, seed, folder, sampling=sampling, profile=table, workers=workers,
                          progress=progress, figures=False).rows
    braked = _braked_at_release(first, study, table, workers)
    counts: dict[str, int] = {name: 0 for name in ("outcome", "release", "min_gap", "uav_accel", "hook_force")}
    violations = 0
    rows = []
    uav: dict[str, int] = {}
    for row in braked:
        if row["uav_outcome"] not in (None, "flying"):
            uav[str(row["uav_outcome"])] = uav.get(str(row["uav_outcome"]), 0) + 1
        broken = _violated(row, robust, tolerance)
        for name in broken:
            counts[name] += 1
        violations += bool(broken)
        rows.append({**row, "robust_violations": ";".join(broken)})
    n = len(braked)
    return RobustCheck(n, int(seed), violations, counts, violations / n, wilson_interval(violations, n), float(risk),
                       uav, rows)


def robust_lqr(robust: RobustLaunch, settings: Any | None = None) -> Any:
    """The feedback gains of the robust command: the position-scheduled LQR (:func:`catapult.control.design_lqr`)
    about the command flown on the nominal scenario, released when its speed reaches the target.

    Parameters
    ----------
    robust : RobustLaunch
        The robust profile.
    settings : catapult.control.ControlSettings, optional
        Weights and sampling (the nominal configuration's ``[control]`` when omitted).

    Returns
    -------
    catapult.control.LqrDesign
        The gains and tables of the law (``gain_Nspm`` at the knots ``position_m``).
    """
    from catapult.control import Reference, design_lqr

    config = robust_verification_config(robust.scenarios[0], robust.problem.target)
    return design_lqr(Reference.of_launch(config, robust.profile_table()), settings)
