"""``catapult demo``: the main job: the derivation checked, the default launch, the optimised launch.

::

    catapult demo [--out DIR]

Checks the derivation against the paper, simulates the default launch (the paper's constant acceleration,
section 8), optimises the thrust profile for its release speed and simulates the optimum. ``--out`` holds
exactly one run (staged, then moved into place, :mod:`catapult.cli.outputs`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from catapult.cli.arguments import add_command
from catapult.cli.outputs import run_folder
from catapult.cli.terminal import Progress, format_value, print_summary
from catapult.errors import ExitCode

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``catapult demo`` to ``subparsers``; returns its parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-commands of ``catapult`` (:func:`catapult.cli.app.build_parser`).
    """
    demo = add_command(subparsers, "demo", "the main job: derivation check, default launch, optimised launch",
                       "Check the derivation against the paper, simulate the default launch, optimise the thrust "
                       "profile for its release speed and simulate the optimum.", run)
    demo.add_argument("--out", default="out/demo", metavar="DIR",
                      help="where to write figures and CSV (replaced as a whole; default: %(default)s)")
    return demo


def run(args: argparse.Namespace) -> int:
    """Run ``catapult demo`` with parsed ``args``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`register`'s parser.
    """
    from catapult.cli.simulate import outcome_message
    from catapult.optimal_control import optimize
    from catapult.optimal_control.optimizer import make_solver, make_transcription, shared_optimizer
    from catapult.optimal_control.plots import save_launch_figures
    from catapult.simulate import simulate_launch
    from catapult.simulate.plots import save_figures
    from derivation.command import paper_check

    progress = Progress(enabled=True)
    with run_folder(args.out, "catapult demo") as stage:
        out = Path(args.out)
        checked = paper_check()
        print(f"1. Derivation: {checked.total} discrepancies with the paper as printed, "
              f"{checked.unexplained} unexplained (details: `catapult derive`):")
        for line in checked.lines:
            print(f"   {line}")
        stale = checked.stale
        print("   generated/ is " + ("up to date" if not stale else "STALE: " + "; ".join(stale)))
        print("\n2. Default launch, the paper's constant acceleration (section 8):")
        progress("simulating the default launch")
        launch = simulate_launch()
        written = launch.write(stage / "launch")
        written += save_figures(launch, stage / "launch")
        print_summary(launch.summary)
        if launch.exit_code != ExitCode.OK:
            print(f"   {outcome_message(launch)}")
        print(f"   {len(written)} files in {out / 'launch'}")

        target = launch.config.launch.release_speed_mps
        print(f"\n3. Optimal thrust profile for a {format_value('release_speed_mps', target)} release "
              "(minimal peak acceleration, the default transcription and solver):")
        progress("building and solving the optimal control problem")
        best = optimize(target_speed=target)
        print_summary({k: v for k, v in best.summary().items() if not isinstance(v, list | dict)})
        # The same NLP re-solved for a 0.5 m/s faster release, from this solution: what a sweep pays per point.
        transcription = make_transcription(None, None)
        optimizer = shared_optimizer(best.problem, transcription, make_solver(None, transcription))
        again = optimizer.solve(best.problem.replace(target_speed_mps=target + 0.5), warm_start=best,
                                raise_on_failure=False)
        print(f"   set-up {best.stats.setup_time_s:.3f} s, cold solve {best.stats.solve_time_s:.3f} s "
              f"({best.stats.iterations} iterations); warm re-solve at {target + 0.5:g} m/s "
              f"{again.stats.solve_time_s:.3f} s ({again.stats.iterations} iterations, {again.status}; its solver "
              f"instance built once in {again.stats.setup_time_s:.3f} s)")
        best.save_profile(stage / "optimal" / "profile.json")
        figures = save_launch_figures(best, stage / "optimal")
        formats = "/".join(sorted({p.suffix.lstrip(".").upper() for p in figures}))
        print(f"   profile {out / 'optimal' / 'profile.json'} and {len({p.stem for p in figures})} figures "
              f"({formats}) in {out / 'optimal'}")
        print("\n4. The optimal profile simulated with the variable-step integrator (catapult simulate --profile):")
        progress("simulating the optimal profile")
        check = best.verify()
        verified = check.result
        verified.write(stage / "optimal_launch")
        save_figures(verified, stage / "optimal_launch")
        print_summary({"release_speed_mps": check.release_speed_mps,
                       "release_speed_mismatch_mps": check.release_speed_mismatch_mps,
                       "min_gap_m": check.min_gap_m, "outcome": check.outcome,
                       "peak_accel_g": verified.summary["peak_accel_g"]})
        if verified.exit_code != ExitCode.OK:
            print(f"   {outcome_message(verified)}")
    codes = [launch.exit_code, verified.exit_code]
    return max(codes) if max(codes) != ExitCode.OK or not stale else ExitCode.REFUSED
