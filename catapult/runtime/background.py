"""The optimised builds of compiled libraries, run in a process of their own while the quick builds serve.

When a process that used quick builds exits, :mod:`catapult.runtime.compiled` starts ``python -m
catapult.runtime.background JOBS`` (``JOBS`` a JSON list of objects: an entry's ``key``, cache ``folder``, Function
``names``, compiler ``command`` and ``flags``, its ``label`` and the path of its generated C, ``source``) in a new
session, at a lower priority, its output appended to ``background.log`` in the cache folder. It builds the
entries one after the other, the way a process in the foreground would (the same lock, the same atomic writes
and record), and removes each source. A later process finds the entries and loads them instead of the quick
builds.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from catapult.runtime.compiled import Compiler, build_entry

__all__ = ["NICENESS", "main"]

#: Added to the process's niceness: the optimised builds yield the cores to the user's work.
NICENESS = 10


def main(argv: list[str] | None = None) -> int:
    """Build the entries described by the JSON list ``argv[0]``; 0 when all of them are in the cache afterwards.

    Parameters
    ----------
    argv : list of str, optional
        The command-line arguments after the module name (default ``sys.argv[1:]``).
    """
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m catapult.runtime.background JOBS (a JSON list of objects)", file=sys.stderr)
        return 2
    try:
        os.nice(NICENESS)
    except (AttributeError, OSError):  # not POSIX, or not allowed: build at the normal priority
        pass
    failed = 0
    for job in json.loads(args[0]):
        source = Path(job["source"])
        try:
            build_entry(job["key"], source.read_text(), job["names"],
                        Compiler(tuple(job["command"]), tuple(job["flags"])), Path(job["folder"]), job["label"])
        except (OSError, RuntimeError) as exc:
            print(f"catapult: the background build of {job['label']} failed: {exc}", file=sys.stderr, flush=True)
            failed += 1
        finally:
            source.unlink(missing_ok=True)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
