"""What the sub-commands of ``catapult`` share when they register: the parser with the exit-code epilog
and the help formatter, and the options that mean the same everywhere (``--config``, ``--profile``,
``--progress``)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from catapult.cli.terminal import HelpFormatter
from catapult.errors import EXIT_CODE_HELP
from catapult.model.profiles import CONSTANT_PROFILE

__all__ = ["add_command", "add_config_option", "add_profile_option", "add_progress_option"]


def add_command(subparsers: argparse._SubParsersAction, name: str, summary: str, description: str,
                run: Callable[[argparse.Namespace], int]) -> argparse.ArgumentParser:
    """Add the sub-command ``name`` whose ``func`` is ``run``, with the exit codes as the epilog of its help.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The sub-commands of ``catapult``.
    name : str
        The sub-command (``"simulate"``).
    summary : str
        One line for the list of sub-commands.
    description : str
        The paragraph at the top of its ``--help``.
    run : callable
        ``run(args) -> exit code``, stored as ``args.func``.

    Returns
    -------
    argparse.ArgumentParser
        The sub-command's parser, for its own options.
    """
    parser = subparsers.add_parser(name, help=summary, description=description, epilog=EXIT_CODE_HELP,
                                   formatter_class=HelpFormatter)
    parser.set_defaults(func=run)
    return parser


def add_config_option(parser: argparse.ArgumentParser) -> None:
    """``--config FILE``: the TOML configuration (``None``, the defaults, when omitted).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    """
    parser.add_argument("--config", type=Path, metavar="FILE", help="TOML configuration (defaults when omitted)")


def add_profile_option(parser: argparse.ArgumentParser) -> None:
    """``--profile constant|FILE``: the motor profile (:data:`catapult.model.profiles.CONSTANT_PROFILE` by default).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    """
    parser.add_argument("--profile", default=CONSTANT_PROFILE, metavar=f"{CONSTANT_PROFILE}|FILE",
                        help=f"'{CONSTANT_PROFILE}': the constant acceleration launch.acceleration_mps2 (default); "
                             "or a catapult-profile/1 JSON file (thrust or acceleration against time or position)")


def add_progress_option(parser: argparse.ArgumentParser) -> None:
    """``--progress | --no-progress``: progress lines on stderr (``None``: on, off under ``--json``).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.
    """
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress lines on stderr (default: on, off under --json)")
