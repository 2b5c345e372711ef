"""The toolkit's exit codes and the one hierarchy of its errors (no dependencies).

Every error the toolkit raises on purpose derives from :class:`CatapultError`; the command line maps the
two kinds to their exit codes in one place (:func:`catapult.cli.main`):

* :class:`CatapultInputError` (also a ``ValueError``): bad input, refused before any work, exit 2. Its
  subclasses are :class:`catapult.model.parameters.ConfigError` (configuration),
  :class:`catapult.model.profiles.ProfileError` (thrust profile), :class:`catapult.simulate.errors.InputRejected`
  (a cart that cannot levitate, a track too short to brake),
  :class:`catapult.optimal_control.errors.ProblemError` (problem or option) and :class:`UsageError` (a bad
  command-line option or output folder), :class:`ArtifactError` (``generated/`` missing or written for another
  contract: run ``catapult derive``);
* any other :class:`CatapultError`: the physics or the solver says no during a run, exit 1
  (:class:`catapult.simulate.errors.SimulationError`, :class:`~catapult.optimal_control.errors.InfeasibleTarget`,
  :class:`~catapult.optimal_control.errors.SolverFailed`).

Anything else that escapes is a bug: the command line prints its traceback and exits 3.
"""

from __future__ import annotations

import enum
import textwrap
from typing import Any, ClassVar

__all__ = ["EXIT_CODE_HELP", "ArtifactError", "CatapultError", "CatapultInputError", "ExitCode", "UsageError"]


class ExitCode(enum.IntEnum):
    """Exit codes of the ``catapult`` command, defined here only (``docs/architecture.md``, Conventions)."""

    OK = 0
    REFUSED = 1
    BAD_INPUT = 2
    INTERNAL = 3
    INTERRUPTED = 130
    PIPE_CLOSED = 141

    @property
    def meaning(self) -> str:
        """One line for ``catapult --help``."""
        return _MEANINGS[self]


_MEANINGS = {
    ExitCode.OK: "success",
    ExitCode.REFUSED: "the physics or the solver says no during a run (rail contact, UAV down, infeasible target, "
                      "solver failure)",
    ExitCode.BAD_INPUT: "bad input, refused before any work (option, configuration, profile, output folder), the "
                        "message naming the flag or field",
    ExitCode.INTERNAL: "internal error: a bug, shown with its traceback",
    ExitCode.INTERRUPTED: "interrupted (Ctrl-C)",
    ExitCode.PIPE_CLOSED: "the reader of the output went away (e.g. `| head`): stopped quietly, as a command killed "
                          "by SIGPIPE",
}

#: The exit codes as the epilog of ``--help`` (wrapped to 79 columns).
EXIT_CODE_HELP = "exit codes:\n" + "\n".join(
    textwrap.fill(c.meaning, 79, initial_indent=f"  {int(c):<4d} ", subsequent_indent=" " * 7) for c in ExitCode)


class CatapultError(Exception):
    """Base of the toolkit's errors: a run the physics or the solver refuses (exit 1) unless a subclass says so.

    Attributes
    ----------
    exit_code : ExitCode
        What ``catapult`` exits with when this error ends a command.
    """

    exit_code: ClassVar[ExitCode] = ExitCode.REFUSED

    def details(self) -> dict[str, Any]:
        """Extra fields of the ``--json`` error object (``{"error": MESSAGE, "exit_code": CODE, ...}``)."""
        return {}


class CatapultInputError(CatapultError, ValueError):
    """Bad input, refused before any work (exit 2); the message names the flag or field, the value and what
    was expected.

    Parameters
    ----------
    message : str
        The whole message, one line.
    field : str, optional
        The field (``group.key``) or flag (``--out``) at fault.
    """

    exit_code: ClassVar[ExitCode] = ExitCode.BAD_INPUT

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field

    def details(self) -> dict[str, Any]:
        return {} if self.field is None else {"field": self.field}


class UsageError(CatapultInputError):
    """A bad command-line option, argument or output location (``field`` is the flag)."""


class ArtifactError(CatapultInputError):
    """``generated/`` is missing an artifact, or was written for other layouts or signatures than the
    contract's (a stale export): refused before any work, with the remedy (``catapult derive``)."""
