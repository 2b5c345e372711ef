"""``python -m catapult.cli``: the ``catapult`` command."""

from catapult.cli.app import main

raise SystemExit(main())
