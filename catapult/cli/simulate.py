"""``catapult simulate``: simulate a launch, write CSV time series and figures, print the summary.

::

    catapult simulate [--config FILE] [--profile constant|FILE] [--integrator cvodes|idas|rk|collocation]
                      [--model rigid|two-body] [--vibration] [--controller none|lqr|mpc [--controller-config FILE]]
                      [--out DIR] [--json] [--no-figures] [--progress | --no-progress]

``--vibration`` also simulates the launch over a uniform rail and reports what the rails' ripple
(``levitation.ripple_amplitude``, ``levitation.joint_depth``) does: the gap dip, the gaps' deviation, its
spectrum and when the excitations ``v / pitch`` and ``v / joint spacing`` cross the heave and pitch modes
(:func:`catapult.simulate.vibration.ripple_response`): a ``"vibration"`` object in the JSON,
``vibration.json``, ``gap_deviation.csv``, ``gap_spectrum.csv`` and the ``ripple`` figure in the folder.

``--controller lqr`` flies the powered section by the position-scheduled LQR (:mod:`catapult.control`)
designed about the profile's open-loop launch on ``--controller-config`` (the nominal model the launcher knows;
default ``--config``), the plant being ``--config``; ``control.csv`` then holds the controller's samples.
``--controller mpc`` flies it by the shrinking-horizon MPC (:mod:`catapult.control.mpc`) about the same launch;
the summary's ``controller_max_compute_s``, ``controller_deadline_misses`` and ``controller_failures`` say what
its real-time iteration cost and whether its QP ever failed.

Exit codes (:class:`catapult.errors.ExitCode`): 0 the UAV was released and flies, and the cart stopped on the
track; 1 the physics or the solver says no (rail contact, overrun, no release, the UAV down, integrator
failure), with one line on stderr saying what happened, when and where; 2 bad input (unreadable or invalid
configuration or profile, an output folder that cannot be written, a configuration that cannot levitate or a
track too short to brake), refused before integrating, with a message naming the field or flag.

The output folder holds exactly one run: the files are written into a staging folder that replaces ``--out``
as a whole (:mod:`catapult.cli.outputs`). With ``--json``, stdout carries exactly one JSON object: the summary
(keys :data:`catapult.simulate.result.SUMMARY_KEYS`), also after a rail contact; after an error,
``{"error": MESSAGE, "exit_code": CODE}``. Everything else goes to stderr, and nothing is written to disk
unless ``--out`` is given.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from catapult.cli.arguments import add_command, add_config_option, add_profile_option, add_progress_option
from catapult.cli.outputs import check_output_folder, run_folder
from catapult.cli.terminal import Progress, print_summary, stdout_to_stderr
from catapult.errors import ExitCode, UsageError
from catapult.model.parameters import CatapultConfig, load_config
from catapult.simulate.events import EventKind
from catapult.simulate.launch import simulate_launch
from catapult.simulate.options import AttachmentModel, IntegratorKind, SimulationOptions
from catapult.simulate.result import LaunchOutcome, LaunchResult
from catapult.simulate.vibration import RippleResponse, ripple_response

__all__ = ["DEFAULT_OUT", "outcome_message", "register", "run"]

#: Output folder without ``--out`` (none under ``--json``).
DEFAULT_OUT = Path("out/simulate")


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``simulate`` sub-command to ``subparsers``; its ``func`` returns the exit code.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-commands of ``catapult``.
    """
    parser = add_command(
        subparsers, "simulate", "simulate a launch (paper section 8): CSV time series, figures, summary",
        "Simulate a launch of the catapult: the cart and UAV attached, the release, then the cart braking and the "
        "UAV in free flight. Writes CSV time series, events, the summary and the figures (paper Figs. 5 and 6, "
        "gaps, pitch, hook force) into DIR, replacing what an earlier run left there.", run)
    add_config_option(parser)
    add_profile_option(parser)
    parser.add_argument("--integrator", choices=[k.value for k in IntegratorKind], default=IntegratorKind.CVODES.value,
                        help="CasADi integrator (default: %(default)s)")
    parser.add_argument("--model", choices=[m.value for m in AttachmentModel], default=AttachmentModel.RIGID.value,
                        help="the attached phase: cart and UAV as one rigid body, or two bodies on the compliant "
                             "hook (default: %(default)s)")
    parser.add_argument("--controller", choices=("none", "lqr", "mpc"), default="none",
                        help="fly the powered section open loop by the profile (none, the default), by the LQR "
                             "about the profile's nominal launch (lqr) or by the shrinking-horizon MPC (mpc)")
    parser.add_argument("--controller-config", type=Path, metavar="FILE",
                        help="the nominal configuration the controller is designed on (default: --config)")
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help=f"output folder (default: {DEFAULT_OUT}; with --json nothing is written without --out)")
    parser.add_argument("--json", action="store_true", help="print one JSON object with the summary on stdout")
    parser.add_argument("--no-figures", action="store_true", help="write the CSV files and the summary only")
    parser.add_argument("--vibration", action="store_true",
                        help="also simulate over a uniform rail and report the rails' ripple: gap dip, deviation, "
                             "spectrum, mode crossings (needs levitation.ripple_amplitude or joint_depth > 0)")
    add_progress_option(parser)
    return parser


#: Events that end a launch badly: what happened and where (the cart's events along the rails, the UAV's downrange).
_ENDINGS: tuple[tuple[EventKind, str, str], ...] = (
    (EventKind.OVERRUN, "the cart overran the end of the track", "x_m = {:.4g} m"),
    (EventKind.TRACK_START, "the cart ran backwards past the start of the rails", "x_m = {:.4g} m"),
    (EventKind.UAV_GROUND, "the UAV hit the ground", "{:.4g} m downrange"),
    (EventKind.UAV_PITCH_LIMIT, "the UAV reached the pitch guard", "{:.4g} m downrange"),
)


def outcome_message(result: LaunchResult) -> str:
    """One line saying how a launch that did not end well ended: what happened, when and where.

    Parameters
    ----------
    result : LaunchResult
        A launch whose :attr:`~LaunchResult.exit_code` is not 0 (for a good one the line says so).
    """
    s = result.summary
    parts: list[str] = []
    if result.contact is not None:
        parts.append(result.contact.report())
    if result.separation is not None and result.separation.touched:
        parts.append(result.separation.report())
    for kind, what, where in _ENDINGS:
        event = result.event(kind)
        if event is not None:
            parts.append(f"{what} at t = {event.time_s:.4f} s, {where.format(event.position_m)}, "
                         f"speed {event.speed_mps:.4g} m/s")
    if s["outcome"] == LaunchOutcome.TIME_LIMIT:
        end = result.cart if result.cart is not None else result.attached
        parts.append(f"the cart had not stopped when its phase reached the time limit at t = {end.t[-1]:.4f} s")
    if not s["released"] and result.contact is None:
        parts.append("the UAV was never released (launch.release criterion not met)")
    if s["thrust_saturated"]:
        parts.append(f"the motor thrust saturated at motor.max_force_N = {result.config.motor.max_force_N:.6g} N")
    if not parts:
        return "the launch ended well: the UAV was released and flies, and the cart stopped on the track"
    return "; ".join(parts)


def _human(result: LaunchResult, written: int, out: Path | None, response: RippleResponse | None = None) -> None:
    # The contact, a mapping, is reported on stderr by outcome_message().
    print_summary({k: v for k, v in result.summary.items() if k != "contact"}, indent="")
    if response is not None:
        vibration = response.summary()
        print("vibration over the rails' ripple (against a uniform rail):")
        print_summary({k: v for k, v in vibration.items() if not isinstance(v, dict | list)})
        for c in vibration["crossings"]:
            when = "never" if c["time_s"] is None else f"at t = {c['time_s']:.4f} s, x_m = {c['position_m']:.4f} m"
            print(f"   {c['excitation']} crosses {c['mode']} ({c['frequency_hz']:.3f} Hz) at "
                  f"{c['speed_mps']:.4g} m/s: {when}")
    if out is not None:
        print(f"wrote {written} files to {out}")


def run(args: argparse.Namespace) -> int:
    """Run ``catapult simulate`` with parsed ``args``; returns the exit code.

    Errors propagate (:func:`catapult.cli.main` turns them into exit codes and messages).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`register`'s parser.
    """
    if args.vibration and args.model != AttachmentModel.RIGID.value:
        raise UsageError(f"--vibration with --model {args.model}: the ripple study compares rigid launches over the "
                         "rippled and a uniform rail; expected --model rigid", field="--vibration")
    out = args.out if args.out is not None else (None if args.json else DEFAULT_OUT)
    if out is not None:
        check_output_folder(out, "--out", "catapult simulate")  # before any work
    progress = Progress(args.progress if args.progress is not None else not args.json)
    with stdout_to_stderr() if args.json else contextlib.nullcontext():
        config = CatapultConfig() if args.config is None else load_config(args.config)
        if args.controller_config is not None and args.controller == "none":
            raise UsageError("--controller-config: only with --controller lqr or mpc", field="--controller-config")
        if args.controller != "none" and (args.vibration or args.model != AttachmentModel.RIGID.value):
            flag = "--vibration" if args.vibration else "--model"
            raise UsageError(f"--controller {args.controller} with {flag}: the closed loop flies the rigid model over "
                             "one rail; expected neither", field="--controller")
        controller = None
        if args.controller != "none":
            from catapult.control import LqrController, MpcController

            nominal = config if args.controller_config is None else load_config(args.controller_config)
            progress(f"designing the {args.controller.upper()} about the nominal launch of profile {args.profile}")
            law = LqrController if args.controller == "lqr" else MpcController
            controller = law.for_launch(nominal, args.profile)
        response = None
        if args.vibration:
            progress(f"simulating the launch over the rippled and over a uniform rail ({args.integrator}, "
                     f"profile {args.profile})")
            options = SimulationOptions(integrator=args.integrator, output_step_s=2e-4)
            response = ripple_response(config, args.profile, options=options)
            result = response.rippled
        else:
            progress(f"simulating the launch ({args.integrator}, {args.model} model, profile {args.profile}, "
                     f"controller {args.controller})")
            result = simulate_launch(config, args.profile, integrator=args.integrator, model=args.model,
                                     controller=controller)
        progress(f"simulated: {result.summary['outcome']}; writing" if out is not None
                 else f"simulated: {result.summary['outcome']}")
        written: list[Path] = []
        if out is not None:
            with run_folder(out, "catapult simulate") as stage:
                written = result.write(stage)
                if response is not None:
                    written += response.write(stage)
                if not args.no_figures:
                    # matplotlib only when figures are drawn (about 1 s of imports every command would pay)
                    from catapult.simulate.plots import ripple_figure, save_figure, save_figures

                    written += save_figures(result, stage)
                    if response is not None:
                        written += save_figure(ripple_figure(response), stage / "ripple")
        if result.exit_code != ExitCode.OK:
            print(f"catapult simulate: {outcome_message(result)}", file=sys.stderr)
    if args.json:
        document = result.summary if response is None else {**result.summary, "vibration": response.summary()}
        print(json.dumps(document, allow_nan=False))
    else:
        _human(result, len(written), out, response)
    return result.exit_code
