"""``catapult simulate``: simulate a launch, write CSV time series and figures, print the summary.

::

    catapult simulate [--config FILE] [--profile constant|FILE] [--integrator cvodes|idas|rk|collocation]
                      [--out DIR] [--json] [--no-figures]

Exit codes (DESIGN.md): 0 the UAV was released and the cart stopped on the track; 1 the physics or the
solver says no (rail contact, with the contact report on stderr; overrun; no release; integrator failure);
2 bad input (unreadable or invalid configuration or profile, a configuration that cannot levitate or a
track too short to brake), with a message naming the field, the value and the expectation.

With ``--json``, stdout carries exactly one JSON object: the summary (keys
:data:`catapult.simulate.result.SUMMARY_KEYS`), also after a rail contact; after an error,
``{"error": MESSAGE, "exit_code": CODE}``. Everything else goes to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path
from typing import TextIO

from catapult._stdio import stdout_to_stderr
from catapult.parameters import CatapultConfig, ConfigError, load_config
from catapult.profiles import ProfileError

from .errors import InputRejected, SimulationError
from .launch import simulate_launch
from .options import IntegratorKind
from .thrust import CONSTANT_PROFILE

__all__ = ["register", "run"]

EXIT_OK, EXIT_PHYSICS, EXIT_INPUT = 0, 1, 2


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``simulate`` sub-command to ``subparsers``; its ``func`` returns the exit code.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-commands of ``catapult``.
    """
    parser = subparsers.add_parser(
        "simulate",
        help="simulate a launch (paper section 8): CSV time series, figures, summary",
        description="Simulate a launch of the catapult: the cart and UAV attached, the release, then the cart "
                    "braking and the UAV in free flight. Writes CSV time series, events, the summary and the "
                    "figures (paper Figs. 5 and 6, gaps, pitch) into DIR.",
    )
    parser.add_argument("--config", type=Path, metavar="FILE", help="TOML configuration (defaults when omitted)")
    parser.add_argument("--profile", default=CONSTANT_PROFILE, metavar=f"{CONSTANT_PROFILE}|FILE",
                        help=f"'{CONSTANT_PROFILE}': the constant acceleration launch.acceleration_mps2 (default); "
                             "or a catapult-profile/1 JSON file (thrust or acceleration against time or position)")
    parser.add_argument("--integrator", choices=[k.value for k in IntegratorKind], default=IntegratorKind.CVODES.value,
                        help="CasADi integrator (default: cvodes)")
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help="output folder (default: out/simulate; with --json, nothing is written without --out)")
    parser.add_argument("--json", action="store_true", help="print one JSON object with the summary on stdout")
    parser.add_argument("--no-figures", action="store_true", help="write the CSV files and the summary only")
    parser.set_defaults(func=run)
    return parser


def _print_human(summary: dict, written: list[Path], out: TextIO) -> None:
    for key, value in summary.items():
        print(f"{key:28s} {value}", file=out)
    if written:
        print(f"wrote {len(written)} files to {written[0].parent}", file=out)


def run(args: argparse.Namespace) -> int:
    """Run ``catapult simulate`` with parsed ``args``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments.
    """
    reply: dict | None = None
    code = EXIT_OK
    with stdout_to_stderr() if args.json else contextlib.nullcontext():
        try:
            config = CatapultConfig() if args.config is None else load_config(args.config)
            result = simulate_launch(config, args.profile, integrator=args.integrator)
        except (ConfigError, ProfileError, InputRejected) as exc:
            print(f"catapult simulate: {exc}", file=sys.stderr)
            code, reply = EXIT_INPUT, {"error": str(exc), "exit_code": EXIT_INPUT}
        except SimulationError as exc:
            print(f"catapult simulate: {exc}", file=sys.stderr)
            code, reply = EXIT_PHYSICS, {"error": str(exc), "exit_code": EXIT_PHYSICS}
        else:
            out = args.out if args.out is not None or args.json else Path("out/simulate")
            try:
                written = [] if out is None else result.write(out, figures=not args.no_figures)
            except OSError as exc:
                print(f"catapult simulate: cannot write to --out {args.out}: {exc}", file=sys.stderr)
                code, reply = EXIT_INPUT, {"error": str(exc), "exit_code": EXIT_INPUT}
            else:
                if result.contact is not None:
                    print(f"catapult simulate: {result.contact.report()}", file=sys.stderr)
                elif result.separation is not None and result.separation.touched:
                    print(f"catapult simulate: {result.separation.report()}", file=sys.stderr)
                elif result.exit_code != EXIT_OK:
                    print(f"catapult simulate: the launch did not end well: {result.summary['outcome']}, "
                          f"released: {result.summary['released']}", file=sys.stderr)
                code, reply = result.exit_code, result.summary
                if not args.json:
                    _print_human(result.summary, written, sys.stdout)
    if args.json and reply is not None:
        print(json.dumps(reply, allow_nan=False))
    return code
