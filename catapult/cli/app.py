"""Command line: ``catapult derive | simulate | optimize | montecarlo | demo`` (``catapult COMMAND --help``).

:func:`main` is the one place where errors become exit codes (:class:`catapult.errors.ExitCode`): a
:class:`~catapult.errors.CatapultInputError` exits 2 and any other :class:`~catapult.errors.CatapultError`
exits 1, each with one line on stderr (and, under ``--json``, ``{"error": MESSAGE, "exit_code": CODE, ...}``
on stdout); Ctrl-C exits 130 with one line; anything else is a bug and exits 3 with its traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import sys
import traceback
from collections.abc import Sequence
from typing import Any, NoReturn

from catapult import __version__
from catapult.cli.terminal import HelpFormatter, InterruptWatch
from catapult.errors import EXIT_CODE_HELP, CatapultError, ExitCode, UsageError

__all__ = ["COMMANDS", "build_parser", "main"]

#: The sub-commands, in the order ``catapult --help`` lists them: each is the module ``catapult.cli.NAME``, whose
#: ``register(subparsers)`` adds its parser (imported when the parser is built, so ``import catapult.cli`` stays
#: light).
COMMANDS: tuple[str, ...] = ("derive", "simulate", "optimize", "montecarlo", "demo")


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are :class:`UsageError` (so :func:`main` reports them like the rest)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see `{self.prog} --help`)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``catapult`` command."""
    parser = _Parser(
        prog="catapult",
        description="Model of the levitating cart of a superconducting magnetic UAV catapult (the FP7 GABRIEL "
                    "prototype): derivation, simulation and optimal control of the launch.",
        epilog=EXIT_CODE_HELP,
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--no-compile", action="store_true",
                        help="evaluate every CasADi Function on its virtual machine, compile nothing (debugging; "
                             "accepted anywhere on the command line; same as CATAPULT_COMPILE=0)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"catapult.cli.{name}").register(sub)
    return parser


def _report(command: str, message: str, code: ExitCode, json_reply: bool, details: dict[str, Any] | None = None
            ) -> int:
    print(f"{command}: {message}", file=sys.stderr)
    if json_reply:
        print(json.dumps({"error": message, "exit_code": int(code), **(details or {})}, allow_nan=False))
    return int(code)


def _pipe_closed() -> int:
    """The reader of stdout closed it (``catapult ... | head``): stop without a traceback, and keep Python from
    complaining again when it flushes stdout at exit."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return int(ExitCode.PIPE_CLOSED)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``catapult`` console script; returns the exit code (:class:`~catapult.errors.ExitCode`).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (``sys.argv[1:]`` by default).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--no-compile" in argv:  # a global flag, also after the command
        argv = ["--no-compile", *(a for a in argv if a != "--no-compile")]
    command, json_reply = "catapult", "--json" in argv
    with InterruptWatch() as interrupt:
        try:
            parser = build_parser()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # --help, --version
                return int(exc.code or 0)
            command, json_reply = f"catapult {args.command}", bool(getattr(args, "json", False))
            if args.no_compile:
                os.environ["CATAPULT_COMPILE"] = "0"  # also for the worker processes this command starts
            return int(args.func(args))
        except KeyboardInterrupt as exc:  # a command may say what it leaves behind (montecarlo: --resume)
            return _report(command, str(exc) or "interrupted", ExitCode.INTERRUPTED, json_reply)
        except BrokenPipeError:
            return _pipe_closed()
        except Exception as exc:
            if interrupt.happened:  # Ctrl-C that a solver or integrator turned into its own failure
                return _report(command, "interrupted", ExitCode.INTERRUPTED, json_reply)
            if isinstance(exc, CatapultError):
                return _report(command, str(exc), exc.exit_code, json_reply, exc.details())
            traceback.print_exc()  # a bug: show where
            return _report(command, f"internal error ({type(exc).__name__}: {exc}): this is a bug, please report "
                                    "it with the traceback above", ExitCode.INTERNAL, json_reply)


if __name__ == "__main__":
    raise SystemExit(main())
