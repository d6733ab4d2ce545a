"""Atomic, durable file writes: a reader sees the old file or the new one, never a half-written one.

The new content goes to a temporary file beside the target (``.STEM.<random>.tmp.SUFFIX``),
is flushed to disk (``fsync``), renamed over the target, and the folder is fsynced so that the
rename itself survives a power cut. The temporary file is created with mode 0666 and the
process umask applied by the kernel, so outputs get the permissions the user chose (a plain
``open()`` would give the same), not the 0600 of :func:`tempfile.mkstemp`. On any exception the
temporary file is removed and the target is left as it was.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path

#: Marks the temporary files (hidden, beside their target) while a write is in progress.
TEMP_MARK = ".tmp"


def temp_path_for(target: Path) -> Path:
    """A fresh temporary name beside ``target``, hidden, keeping its suffix for writers."""
    return target.with_name(f".{target.stem}.{secrets.token_hex(6)}{TEMP_MARK}{target.suffix}")


def write_atomic(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` atomically and durably."""
    payload = data.encode("utf-8") if isinstance(data, str) else bytes(data)

    def write(tmp: str) -> None:
        with open(tmp, "wb") as handle:
            handle.write(payload)

    return write_atomic_with(path, write)


def write_atomic_with(path: str | os.PathLike, writer: Callable[[str], object]) -> Path:
    """Call ``writer(tmp_path)`` to produce the file, then move it over ``path`` atomically.

    ``tmp_path`` exists (empty, mode 0666 minus the umask) when ``writer`` is called and keeps
    the target's suffix. On any exception the temporary file is removed and ``path`` is left as
    it was.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path_for(target)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    os.close(fd)
    try:
        writer(str(tmp))
        fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(target.parent)
    return target


def fsync_file(path: str | os.PathLike) -> None:
    """Flush a written file's data to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(folder: str | os.PathLike) -> None:
    """Flush a folder's entries (renames, removals) to the disk."""
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
