"""Atomic file writes: a temporary file in the target folder, then ``os.replace``.

A reader never sees a half-written file, and a failed write leaves the old file untouched.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["stale_temporaries", "write_bytes_atomic", "write_text_atomic"]


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> bool:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : str or path-like
        The file.
    data : bytes
        Its new content.

    Returns
    -------
    bool
        True when the file changed, False when it already held exactly these bytes (it is then left
        untouched, so its modification time does not change).
    """
    target = Path(path)
    if target.is_file() and target.read_bytes() == data:
        return False
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        # mkstemp creates 0600; give the file the mode an ordinary write would (an existing file keeps its own).
        os.chmod(tmp, target.stat().st_mode & 0o7777 if target.exists() else 0o644)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return True


def stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Temporary files (``.NAME.XXXXXXXX.tmp``) that an interrupted write left in ``folder`` or below it.

    :func:`write_bytes_atomic` removes its temporary file when it fails or is interrupted in Python; a process
    killed between creating and renaming it leaves one behind. The files they were to replace are intact.

    Parameters
    ----------
    folder : path-like
        Searched with its sub-folders; a missing folder has none.
    """
    root = Path(folder)
    if not root.is_dir():
        return []
    return sorted(p for p in root.rglob(".*.tmp") if p.is_file() and len(p.name.split(".")) >= 4)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> bool:
    """Write UTF-8 ``text`` with ``\\n`` line ends to ``path`` atomically (see :func:`write_bytes_atomic`).

    Parameters
    ----------
    path : str or path-like
        The file.
    text : str
        Its new content.
    """
    return write_bytes_atomic(path, text.encode("utf-8"))
