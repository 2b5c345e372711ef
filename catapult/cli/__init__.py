"""The ``catapult`` command, the top floor: one module per sub-command, and what they share.

* :mod:`catapult.cli.app`: :func:`main` (the console script) and :func:`build_parser`; errors become exit
  codes there and nowhere else;
* the sub-commands, each with ``register(subparsers)`` and ``run(args)``: :mod:`~catapult.cli.derive`,
  :mod:`~catapult.cli.simulate`, :mod:`~catapult.cli.optimize`, :mod:`~catapult.cli.montecarlo`,
  :mod:`~catapult.cli.demo`;
* shared: :mod:`~catapult.cli.arguments` (options that mean the same everywhere), :mod:`~catapult.cli.terminal`
  (progress, summaries, Ctrl-C), :mod:`~catapult.cli.outputs` (run folders: checked, staged, moved into place).

No module below this package imports it (``tests/test_layering.py``).
"""

from catapult.cli.app import build_parser, main

__all__ = ["build_parser", "main"]
