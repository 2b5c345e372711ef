"""``catapult montecarlo``: N launches over sampled parameters, on Dask or in-process.

::

    catapult montecarlo --samples N --seed S --uncertainty FILE [--config FILE] [--profile constant|FILE]
                        [--sampling random|lhs|sobol|saltelli] [--workers K | --scheduler tcp://HOST:PORT]
                        [--chunk-size C] [--resume] [--parquet] [--no-figures] [--json]
                        [--controller none|lqr|mpc] --out DIR

Writes ``DIR/samples.csv`` (``sample``, the uncertain fields, the outputs), ``DIR/statistics.json``, the
figures and ``DIR/chunks/`` (the rows of each finished chunk, read back by ``--resume``). ``DIR`` is a run
folder (:mod:`catapult.cli.outputs`): new, empty, or a study's own (its run marker lists its files and owns
``chunks/``); a folder of other files (``/``, the checkout's ``generated/``), of another command's run or
holding a file the study did not write is refused before anything is written, as are a malformed or
unreachable ``--scheduler``, ``--parquet`` without pyarrow and a ``--samples`` or ``--workers`` above its
bound. Progress goes to
stderr, silent under ``--json``, which prints one JSON object on stdout: ``samples``, ``computed``,
``engine``, ``elapsed_s``, ``failure`` (the ``any`` failure's count, probability, Wilson interval), ``out``,
and with ``--controller`` ``release_speed_error`` (the 99 % quantile of its magnitude with its interval, the
share within 0.05 m/s). ``--controller none`` flies the nominal launch's thrust table open loop on every
sample, ``lqr`` the LQR designed about it, ``mpc`` the shrinking-horizon MPC (:mod:`catapult.studies.controlled`);
the printed summary adds the controllers' worst computation time per sample, their deadline misses and QP
failures (the columns ``controller_max_compute_s``, ``controller_deadline_misses``, ``controller_failures``).

Exit codes (``ExitCode``): 0 the study finished (its failing samples are results, not errors); 2 bad input
(an invalid uncertainty table, configuration or profile, a bad option, an output folder holding another
study, an unreachable scheduler) with a message naming the field or flag; 130 interrupted (finished chunks
stay on disk: rerun with ``--resume``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from catapult.cli.arguments import add_command, add_config_option, add_profile_option
from catapult.cli.outputs import check_output_folder, read_marker, write_marker
from catapult.cli.terminal import stdout_to_stderr
from catapult.errors import ExitCode, UsageError
from catapult.studies.controlled import ControllerChoice
from catapult.studies.montecarlo import SCHEDULER_ENV, run_study
from catapult.studies.sampling import Sampling
from catapult.studies.uncertainty import load_study

__all__ = ["COMMAND", "register", "run"]

#: The command recorded in the study folder's run marker (:mod:`catapult.cli.outputs`).
COMMAND = "catapult montecarlo"
#: The files of a study known before it runs; its figures join the marker when they are written.
_TABLES = ("study.json", "samples.csv", "statistics.json")

def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``montecarlo`` sub-command to ``subparsers``; its ``func`` returns the exit code.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-commands of ``catapult``.
    """
    parser = add_command(
        subparsers, "montecarlo",
        "Monte Carlo launches over uncertain parameters (Dask): table, statistics, sensitivities, figures",
        "Launch the catapult N times over parameters sampled from the [uncertainty] table; record each launch's "
        "summary and failure, then the statistics (quantiles, failure probabilities with Wilson intervals, "
        "Spearman sensitivities) and figures.", run)
    parser.add_argument("--samples", type=int, required=True, metavar="N", help="number of launches")
    parser.add_argument("--seed", type=int, required=True, metavar="S", help="seed of the design (>= 0)")
    parser.add_argument("--uncertainty", type=Path, metavar="FILE",
                        help="TOML file with the [uncertainty] table (and optionally [requirements] and "
                             "configuration tables); default: the [uncertainty] table of --config")
    add_config_option(parser)
    add_profile_option(parser)
    parser.add_argument("--sampling", choices=[s.value for s in Sampling], default=Sampling.RANDOM.value,
                        help="design: plain random (default), Latin hypercube, Sobol', or saltelli (Sobol' "
                             "indices by SALib; N a multiple of fields + 2)")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, metavar="K",
                        help="local worker processes (default: one per core; 1: in-process)")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help=f"an existing Dask scheduler, tcp://HOST:PORT (default: ${SCHEDULER_ENV} when set)")
    parser.add_argument("--chunk-size", type=int, metavar="C", help="launches per task (default: automatic)")
    parser.add_argument("--resume", action="store_true",
                        help="complete the study in --out, launching only the missing samples")
    parser.add_argument("--parquet", action="store_true", help="also write samples.parquet (needs pyarrow)")
    parser.add_argument("--no-figures", action="store_true", help="write the table and the statistics only")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout; no progress")
    parser.add_argument("--controller", choices=[c.value for c in ControllerChoice],
                        help="fly every launch by the nominal thrust table open loop (none), by the LQR about "
                             "the nominal launch (lqr) or by the shrinking-horizon MPC (mpc); each reports the "
                             "release-speed error (default: the profile as given)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    return parser


def _written(paths: list[Path]) -> str:
    """What a study wrote, for a person: its tables by name, its figures counted (each as PNG and SVG), and the
    chunks folder."""
    figures = {p.stem for p in paths if p.suffix in (".png", ".svg")}
    names = [p.name for p in paths if p.suffix not in (".png", ".svg")]
    if figures:
        names.append(f"{len(figures)} figures (PNG and SVG)")
    return ", ".join(names) + " and chunks/"


def run(args: argparse.Namespace) -> int:
    """Run ``catapult montecarlo`` with parsed ``args``; returns the exit code.

    Errors propagate (:func:`catapult.cli.main` turns them into exit codes and messages); an interruption
    says how to resume.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments.
    """
    with stdout_to_stderr() if args.json else contextlib.nullcontext():
        if args.uncertainty is None and args.config is None:
            raise UsageError("--uncertainty: give the uncertainty file (or a --config holding an [uncertainty] "
                             "table)", field="--uncertainty")
        out = check_output_folder(args.out, "--out", COMMAND, whole=False)  # a study writes into its folder
        study = load_study(args.uncertainty, args.config)
        marker = read_marker(out) if out.is_dir() else None
        owned = set(marker["files"] if marker is not None else [])
        owned |= {*_TABLES, *(["samples.parquet"] if args.parquet else [])}

        def prepare() -> None:  # every input checked: the folder becomes the study's before its first file
            out.mkdir(parents=True, exist_ok=True)
            write_marker(out, COMMAND, owned, ["chunks"])

        try:
            result = run_study(study, args.samples, args.seed, out, sampling=args.sampling,
                               profile=args.profile, workers=args.workers, scheduler=args.scheduler,
                               resume=args.resume, chunk_size=args.chunk_size,
                               progress=None if args.json else sys.stderr, figures=not args.no_figures,
                               parquet=args.parquet, prepare=prepare, controller=args.controller)
        except KeyboardInterrupt:  # one line on stderr: the command line reports the message of this one
            raise KeyboardInterrupt(f"interrupted; the finished chunks are in {args.out / 'chunks'}: run the same "
                                    "command with --resume to complete the study") from None
        owned |= {p.relative_to(out).as_posix() for p in result.written}
        write_marker(out, COMMAND, (f for f in owned if (out / f).is_file()), ["chunks"])
        stats = result.statistics
        reply = {"samples": len(result.rows), "computed": result.computed, "engine": result.engine,
                 "elapsed_s": result.elapsed_s, "failure": stats["failure"]["any"], "out": str(args.out)}
        if "release_speed_error" in stats:
            reply["release_speed_error"] = stats["release_speed_error"]
        if not args.json:
            anyf = stats["failure"]["any"]
            lo, hi = anyf["wilson_ci95"]
            print(f"{len(result.rows)} samples ({result.computed} launched, {result.engine}, "
                  f"{result.elapsed_s:.1f} s); failure probability {anyf['probability']:.4g} "
                  f"(95 % Wilson interval [{lo:.4g}, {hi:.4g}]); wrote {_written(result.written)} to {args.out}")
            for mode, entry in stats["failure"].items():
                if mode != "any":
                    print(f"  {mode:28s} {entry['count']} of {len(result.rows)}")
            if "release_speed_error" in stats:
                e = stats["release_speed_error"]
                lo, hi = e["abs_quantile_0.99_ci95_mps"]
                print(f"  release-speed error ({args.controller}): 99 % quantile of |error| "
                      f"{e['abs_quantile_0.99_mps']:.4g} m/s (95 % interval [{lo}, {hi}]); within "
                      f"{e['tolerance_mps']:g} m/s: {e['within_tolerance']} of {len(result.rows)}")
                if (cost := e.get("controller")) is not None:
                    print(f"  controller: worst computation of one sample {1e6 * cost['max_compute_s']:.0f} us; "
                          f"deadline misses {cost['deadline_misses']}, solver failures {cost['failures']} "
                          "(samples, all launches)")
            if stats["constant_outputs"]:
                print("  constant to the launches' accuracy (no sensitivities):", ", ".join(stats["constant_outputs"]))
    if args.json:
        print(json.dumps(reply, allow_nan=False))
    return ExitCode.OK
