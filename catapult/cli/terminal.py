"""What the command line prints: stdout kept for the one JSON object of ``--json`` (everything else goes to
stderr), values with their units for people, and progress of long work on stderr."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from typing import TextIO

__all__ = ["HelpFormatter", "InterruptWatch", "Progress", "format_value", "print_summary", "raise_if_interrupted",
           "stdout_to_stderr", "unit_of"]


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Send everything written to stdout, from Python or from C libraries (integrators, solvers), to stderr."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:
        saved = None
    try:
        if saved is not None:
            os.dup2(2, 1)
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stderr.flush()
        if saved is not None:
            os.dup2(saved, 1)
            os.close(saved)


#: Units of the key suffixes of summaries and results (``release_speed_mps`` is in m/s), longest first.
_UNITS: tuple[tuple[str, str], ...] = (
    ("_mps2", "m/s^2"), ("_kgm2", "kg m^2"), ("_Nm", "N m"), ("_mps", "m/s"), ("_rad", "rad"), ("_kg", "kg"),
    ("_s", "s"), ("_m", "m"), ("_g", "g"), ("_N", "N"), ("_J", "J"), ("_W", "W"),
)


#: Lengths a person reads in millimetres: the gaps (about 10 mm) and the UAV's clearance (a few mm), whose
#: metres would read 0.00661718.
_MILLIMETRE_WORDS: tuple[str, ...] = ("gap", "clearance")


def unit_of(key: str) -> str:
    """The unit a key's suffix names (``"m/s"`` for ``release_speed_mps``), or ``""``.

    Parameters
    ----------
    key : str
        A summary key whose suffix names its unit (``_mps``, ``_m``, ``_s``, ...).
    """
    return next((unit for suffix, unit in _UNITS if key.endswith(suffix)), "")


def format_value(key: str, value: object) -> str:
    """A value for a person: 6 significant digits and the unit of ``key``; ``yes``/``no``; ``-`` for none.

    Angles in radians also show degrees; gaps and clearances (lengths whose key names one) are shown in mm.
    Lists are joined with commas, mappings shown as ``key=value``.

    Parameters
    ----------
    key : str
        The value's name; its suffix gives the unit (:func:`unit_of`).
    value : object
        A number, bool, None, string, list or mapping.
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int | float):
        unit = unit_of(key)
        if unit == "m" and any(word in key for word in _MILLIMETRE_WORDS):
            return f"{value * 1e3:.6g} mm"
        text = f"{value:.6g}" + (f" {unit}" if unit else "")
        if unit == "rad":
            text += f" ({math.degrees(value):.4g} deg)"
        return text
    if isinstance(value, dict):
        return ", ".join(f"{k}={format_value(str(k), v)}" for k, v in value.items())
    if isinstance(value, list | tuple):
        return ", ".join(format_value(key, v) for v in value)
    return str(value)


def print_summary(summary: dict, out: TextIO | None = None, indent: str = "   ") -> None:
    """Print a summary as ``name  value unit`` lines (see :func:`format_value`).

    Parameters
    ----------
    summary : dict
        Names and values.
    out : TextIO, optional
        Where to print (stdout by default).
    indent : str
        Put before every line.
    """
    stream = sys.stdout if out is None else out
    width = max((len(k) for k in summary), default=0)
    for key, value in summary.items():
        print(f"{indent}{key:{width}s}  {format_value(key, value)}", file=stream)


class Progress:
    """Progress of long work, one line at a time on stderr, each with the elapsed time.

    Parameters
    ----------
    enabled : bool
        Print (False: silent, as under ``--json`` unless ``--progress`` is given).
    stream : TextIO, optional
        Where to print (``sys.stderr`` at call time by default).
    """

    def __init__(self, enabled: bool, stream: TextIO | None = None) -> None:
        self.enabled = enabled
        self.stream = stream
        self.start = time.perf_counter()

    def __call__(self, message: str) -> None:
        """Print ``[  12.3 s] message`` (when enabled)."""
        if self.enabled:
            stream = sys.stderr if self.stream is None else self.stream
            print(f"[{time.perf_counter() - self.start:7.1f} s] {message}", file=stream, flush=True)


class InterruptWatch:
    """Notice Ctrl-C even where a C library turns it into its own error (IPOPT's ``NonIpopt_Exception_Thrown``,
    an integrator failure), so that the command line still reports an interruption (exit 130).

    Use as a context manager around a command; SIGINT still raises :class:`KeyboardInterrupt` as usual, and
    :attr:`happened` stays True afterwards. Outside the main thread, or when SIGINT is not Python's default
    handler (ignored by the shell, or handled by the caller), it changes nothing.
    """

    active: InterruptWatch | None = None

    def __init__(self) -> None:
        self.happened = False
        self._previous: object = None

    def _handler(self, signum: int, frame: object) -> None:
        self.happened = True
        raise KeyboardInterrupt

    def __enter__(self) -> InterruptWatch:
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous = signal.signal(signal.SIGINT, self._handler)
        InterruptWatch.active = self
        return self

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)  # type: ignore[arg-type]
        InterruptWatch.active = None


def raise_if_interrupted() -> None:
    """Raise :class:`KeyboardInterrupt` when Ctrl-C came during a step that swallowed it (a sweep point)."""
    if InterruptWatch.active is not None and InterruptWatch.active.happened:
        raise KeyboardInterrupt


class HelpFormatter(argparse.HelpFormatter):
    """``--help`` text: descriptions wrapped to the terminal, texts with their own line breaks (the exit-code
    table of the epilog) kept as written.

    Parameters
    ----------
    prog : str
        The program's name in the usage line.
    indent_increment, max_help_position, width : int, optional
        As for :class:`argparse.HelpFormatter`.
    """

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if "\n" in text:
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)
