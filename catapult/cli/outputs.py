"""Output folders of the command line: checked before any work, and always holding exactly one run.

:func:`check_output_folder` refuses (exit 2, naming the flag) a location that is a file, lies below a file,
cannot be written, or is a folder of someone else's files, before anything is solved or integrated.
:func:`run_folder` gives the command a fresh staging folder beside the target; when the command succeeds the
staging folder replaces the target in one rename, so the target never mixes two runs (no ``cart.csv`` of an
earlier run beside the summary of a later one, no figures left behind by ``--no-figures``). When the command
fails or is interrupted the staging folder is removed and the target keeps the previous run.

A run folder carries the marker file :data:`MARKER`; only an empty folder or a folder with the marker is
replaced, so a mistyped ``--out ~`` never deletes anything.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from catapult.errors import UsageError

__all__ = ["MARKER", "check_output_folder", "check_writable_folder", "run_folder"]

#: Marks a folder written by a ``catapult`` run (and so replaceable by the next run).
MARKER = ".catapult-run.json"


def _nearest_existing(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path(path.anchor or ".")


def check_writable_folder(path: str | os.PathLike[str], flag: str) -> Path:
    """Refuse a folder location that cannot be created or written; return it as a :class:`~pathlib.Path`.

    Parameters
    ----------
    path : path-like
        The folder (it need not exist yet).
    flag : str
        The option that named it (``--out``), for the message.

    Raises
    ------
    UsageError
        ``path`` is a file, lies below a file, or neither it nor its nearest existing parent can be written.
    """
    folder = Path(path)
    if str(path) == "":
        raise UsageError(f"{flag} '': expected a folder", field=flag)
    existing = _nearest_existing(folder.absolute())
    if not existing.is_dir():
        where = "is a file" if existing == folder.absolute() else f"lies below the file {existing}"
        raise UsageError(f"{flag} {folder} {where}: expected a folder", field=flag)
    try:  # a real probe: os.access says yes to root on a read-only file system
        fd, probe = tempfile.mkstemp(prefix=".catapult-probe.", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise UsageError(f"{flag} {folder}: cannot write in {existing} ({reason}): expected a writable folder",
                         field=flag) from None
    return folder


def check_output_folder(path: str | os.PathLike[str], flag: str = "--out") -> Path:
    """:func:`check_writable_folder`, and the folder is new, empty, or holds an earlier run (:data:`MARKER`).

    Parameters
    ----------
    path : path-like
        The output folder (it need not exist yet).
    flag : str
        The option that named it, for the message.

    Raises
    ------
    UsageError
        As :func:`check_writable_folder`, or the folder holds files that no ``catapult`` run wrote.
    """
    folder = check_writable_folder(path, flag)
    if folder.is_dir() and any(folder.iterdir()) and not (folder / MARKER).is_file():
        raise UsageError(f"{flag} {folder} holds files that no catapult run wrote (no {MARKER}): expected a new "
                         "or empty folder, or the folder of an earlier run", field=flag)
    return folder


@contextlib.contextmanager
def run_folder(path: str | os.PathLike[str], command: str, flag: str = "--out") -> Iterator[Path]:
    """Stage a run's outputs and move them into ``path`` as a whole when the block succeeds.

    Parameters
    ----------
    path : path-like
        The output folder (checked with :func:`check_output_folder` first).
    command : str
        The command that writes it, recorded in :data:`MARKER`.
    flag : str
        The option that named the folder.

    Yields
    ------
    pathlib.Path
        An empty staging folder beside ``path`` to write into.
    """
    target = check_output_folder(path, flag)
    parent = target.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent))
    try:
        yield stage
        files = sorted(p.relative_to(stage).as_posix() for p in stage.rglob("*") if p.is_file())
        (stage / MARKER).write_text(json.dumps({"command": command, "files": files}, indent=1) + "\n")
        os.chmod(stage, 0o755)  # mkdtemp makes it 0700
        _commit(stage, target, parent, flag)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)


#: How often a commit retries when another run replaced the folder between its two renames.
_COMMIT_ATTEMPTS = 100


def _commit(stage: Path, target: Path, parent: Path, flag: str) -> None:
    """Move the earlier run out of ``target`` and ``stage`` into its place.

    Two commands writing the same folder at once both succeed and the folder holds the run that committed
    last, whole: when another run lands in ``target`` between moving the old one aside and renaming
    ``stage`` (``ENOTEMPTY``), that run is moved aside too and the rename is tried again.
    """
    graveyard = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old.tmp", dir=parent))
    try:
        for attempt in range(_COMMIT_ATTEMPTS):
            if target.exists():
                check_output_folder(target, flag)  # still an earlier run (or empty), never someone's files
                with contextlib.suppress(FileNotFoundError):  # another run moved it aside first
                    os.replace(target, graveyard / f"run{attempt}")
            try:
                os.replace(stage, target)
                return
            except OSError as exc:
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
        raise UsageError(f"{flag} {target}: other runs kept replacing it ({_COMMIT_ATTEMPTS} attempts): expected "
                         "one command at a time to write it", field=flag)
    finally:
        shutil.rmtree(graveyard, ignore_errors=True)
