"""Output folders of the command line: checked before any work, and always holding exactly one run.

:func:`check_output_folder` refuses (exit 2, naming the flag) a location that is a file, lies below a file,
cannot be written, or is a folder of someone else's files, before anything is solved or integrated.
:func:`run_folder` gives the command a fresh staging folder beside the target; when the command succeeds the
staging folder replaces the target in one rename, so the target never mixes two runs (no ``cart.csv`` of an
earlier run beside the summary of a later one, no figures left behind by ``--no-figures``). When the command
fails or is interrupted the staging folder is removed and the target keeps the previous run.

A run folder carries the marker file :data:`MARKER`: the command that wrote it and every file it wrote
(``files``), and the sub-folders that are wholly its own (``folders``, such as a study's ``chunks/``). Only
an empty folder, or the folder of an earlier run of the same sub-command holding nothing its marker does not
list, is replaced or written into, so a mistyped ``--out ~`` never deletes anything, and neither does a run
re-using a folder in which a user saved a file of their own (the run is refused, naming the file).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from catapult.contract.atomic import write_text_atomic
from catapult.errors import UsageError

__all__ = ["MARKER", "check_output_folder", "check_writable_folder", "read_marker", "run_folder", "write_marker"]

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


def _sub_command(command: str) -> str:
    """``catapult optimize`` of ``catapult optimize --sweep``: runs of one sub-command replace each other."""
    return " ".join(command.split()[:2])


def read_marker(folder: str | os.PathLike[str], flag: str = "--out") -> dict[str, Any] | None:
    """The :data:`MARKER` of ``folder`` (``command``, ``files``, ``folders``), or None when it has none.

    Parameters
    ----------
    folder : path-like
        A run folder.
    flag : str
        The option that named it, for the message.

    Raises
    ------
    UsageError
        The marker is not the JSON object a run writes.
    """
    path = Path(folder) / MARKER
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UsageError(f"{flag} {folder}: its {MARKER} is unreadable ({exc}): expected the marker a catapult run "
                         "writes; choose another folder", field=flag) from None
    lists = ("files", "folders")
    if not (isinstance(data, dict) and isinstance(data.get("command"), str)
            and all(isinstance(data.get(k, []), list) and all(isinstance(v, str) for v in data.get(k, []))
                    for k in lists)):
        raise UsageError(f"{flag} {folder}: its {MARKER} is not a catapult run marker (expected an object with "
                         "'command' and the list of 'files'); choose another folder", field=flag)
    for entry in (*data.get("files", []), *data.get("folders", [])):
        parts = Path(entry).parts
        if not parts or Path(entry).is_absolute() or ".." in parts:
            raise UsageError(f"{flag} {folder}: its {MARKER} lists {entry!r}: expected paths inside the folder; "
                             "choose another folder", field=flag)
    return {"command": data["command"], "files": list(data.get("files", [])), "folders": list(data.get("folders", []))}


def write_marker(folder: str | os.PathLike[str], command: str, files: Iterable[str],
                 folders: Iterable[str] = ()) -> None:
    """Write ``folder``'s :data:`MARKER` atomically: the command, the files it wrote and its own sub-folders.

    Parameters
    ----------
    folder : path-like
        The run folder (existing).
    command : str
        The command that writes it (``catapult montecarlo``).
    files : iterable of str
        The files the run wrote, relative to ``folder`` (POSIX form).
    folders : iterable of str
        Sub-folders whose whole content is the run's (relative, POSIX form); left out of the marker when empty.
    """
    data: dict[str, Any] = {"command": command, "files": sorted(set(files))}
    if folders := sorted(set(folders)):
        data["folders"] = folders
    write_text_atomic(Path(folder) / MARKER, json.dumps(data, indent=1) + "\n")


def _foreign(folder: Path, marker: dict[str, Any]) -> str | None:
    """The first entry of ``folder`` that its marker does not list (a user's file), or None."""
    files = set(marker["files"])
    owned = {Path(f) for f in marker["folders"]}
    parents = {parent for f in files for parent in Path(f).parents} | {p for f in owned for p in f.parents}
    for entry in sorted(folder.rglob("*"), key=lambda p: (p.is_dir(), p)):  # a user's file before its folder
        rel = entry.relative_to(folder)
        name = rel.as_posix()
        if name == MARKER or name in files or rel in parents or rel in owned or any(o in rel.parents for o in owned):
            continue
        temporary = _ATOMIC_TEMPORARY.fullmatch(rel.name)
        if temporary and (rel.parent / temporary.group(1)).as_posix() in files | {MARKER}:
            continue  # the temporary of an atomic write of one of the run's files, left by a killed process
        return name
    return None


#: The temporary file of an atomic write of NAME (:mod:`catapult.contract.atomic`): ``.NAME.XXXXXXXX.tmp``.
_ATOMIC_TEMPORARY = re.compile(r"\.(.+)\.[^.]+\.tmp")


def check_output_folder(path: str | os.PathLike[str], flag: str = "--out", command: str | None = None, *,
                        whole: bool = True) -> Path:
    """:func:`check_writable_folder`, and the folder is new, empty, or holds an earlier run (:data:`MARKER`).

    Parameters
    ----------
    path : path-like
        The output folder (it need not exist yet).
    flag : str
        The option that named it, for the message.
    command : str, optional
        The command about to write it: a folder of another sub-command's run is refused.
    whole : bool
        The run replaces the folder as a whole (:func:`run_folder`): a folder holding the current one is refused.

    Raises
    ------
    UsageError
        As :func:`check_writable_folder`; or the folder holds files that no ``catapult`` run wrote, the run of
        another sub-command, or a file (or folder) that its run's marker does not list.
    """
    folder = check_writable_folder(path, flag)
    here, real = Path(os.path.realpath(os.getcwd())), Path(os.path.realpath(folder))
    if whole and (real == here or real in here.parents):
        raise UsageError(f"{flag} {folder}: the run replaces its folder as a whole, and this one holds the current "
                         "folder: expected a folder inside it (such as out/run)", field=flag)
    if not folder.is_dir() or not any(folder.iterdir()):
        return folder
    marker = read_marker(folder, flag)
    if marker is None:
        raise UsageError(f"{flag} {folder} holds files that no catapult run wrote (no {MARKER}): expected a new "
                         "or empty folder, or the folder of an earlier run", field=flag)
    if command is not None and _sub_command(marker["command"]) != _sub_command(command):
        raise UsageError(f"{flag} {folder} holds a run of `{marker['command']}`: expected a new or empty folder, or "
                         f"the folder of an earlier `{_sub_command(command)}` run", field=flag)
    foreign = _foreign(folder, marker)
    if foreign is not None:
        raise UsageError(f"{flag} {folder}: {foreign} was not written by the catapult run there (its {MARKER} does "
                         "not list it): move it out of the folder, or choose another folder", field=flag)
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
    # The folder itself, not a link to it (the link stays; the folder it names is replaced), as an absolute path.
    target = Path(os.path.realpath(check_output_folder(path, flag, command)))
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent))
    try:
        yield stage
        write_marker(stage, command, (p.relative_to(stage).as_posix() for p in stage.rglob("*") if p.is_file()))
        os.chmod(stage, 0o755)  # mkdtemp makes it 0700
        _commit(stage, target, parent, flag, command)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)


#: How often a commit retries when another run replaced the folder between its two renames.
_COMMIT_ATTEMPTS = 100


def _commit(stage: Path, target: Path, parent: Path, flag: str, command: str) -> None:
    """Move the earlier run out of ``target`` and ``stage`` into its place.

    Two commands writing the same folder at once both succeed and the folder holds the run that committed
    last, whole: when another run lands in ``target`` between moving the old one aside and renaming
    ``stage`` (``ENOTEMPTY``), that run is moved aside too and the rename is tried again.
    """
    graveyard = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old.tmp", dir=parent))
    try:
        for attempt in range(_COMMIT_ATTEMPTS):
            if target.exists():
                check_output_folder(target, flag, command)  # still an earlier run (or empty), never someone's files
                try:
                    os.replace(target, graveyard / f"run{attempt}")
                except FileNotFoundError:  # another run moved it aside first
                    pass
                except OSError as exc:
                    if exc.errno == errno.EBUSY:  # a mount point: it cannot be moved aside
                        raise UsageError(f"{flag} {target}: it cannot be replaced ({exc.strerror}): expected a "
                                         "folder that is not a mount point", field=flag) from None
                    raise
            try:
                os.replace(stage, target)
                return
            except OSError as exc:
                if exc.errno == errno.EBUSY:  # a mount point, or a folder in use that cannot be renamed
                    raise UsageError(f"{flag} {target}: it cannot be replaced ({exc.strerror}): expected a folder "
                                     "that is not a mount point", field=flag) from None
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
        raise UsageError(f"{flag} {target}: other runs kept replacing it ({_COMMIT_ATTEMPTS} attempts): expected "
                         "one command at a time to write it", field=flag)
    finally:
        shutil.rmtree(graveyard, ignore_errors=True)
