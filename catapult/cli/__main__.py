"""``python -m catapult.cli``: the ``catapult`` command."""

from catapult.cli.main import main

raise SystemExit(main())
