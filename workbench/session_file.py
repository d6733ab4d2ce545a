"""Opening session files safely: regular files only, never a link out of the sessions folder.

A sessions folder is shared with whoever can write to it, and a session's name comes from a
browser. So a session file is opened only after :func:`os.lstat` shows a regular file, or a
symbolic link whose target (all links resolved) is a regular file inside the same folder; it
is opened with ``O_NOFOLLOW | O_NONBLOCK`` (a FIFO or device swapped in meanwhile neither
blocks nor is read: :func:`os.fstat` on the open descriptor is checked again), and read up to a
size bound. Everything refused is a :class:`~core.errors.SessionError` naming the file and why.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from core.errors import SessionError

#: Largest session document read, in bytes (a layout of the planner's 200k samples is ~25 MB).
MAX_DOCUMENT_BYTES = 64 * 2**20

_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    """What a non-regular file is, in words."""
    return next((text for test, text in _KINDS if test(mode)), "not a regular file")


def checked_path(
    path: str | os.PathLike, folder: str | os.PathLike | None = None, what: str = "file"
) -> Path:
    """The real path of ``path`` if it is a regular file in ``folder`` (default: its own folder).

    A symbolic link is accepted only when its fully resolved target is a regular file inside
    ``folder``. Nothing is opened; ``what`` names the file in messages.

    Raises:
        SessionError: Missing, not a regular file, or a link out of the folder.
    """
    p = Path(path)
    root = Path(folder) if folder is not None else p.parent
    try:
        info = os.lstat(p)
        real = p
        if stat.S_ISLNK(info.st_mode):
            real = Path(os.path.realpath(p))
            if not real.is_relative_to(Path(os.path.realpath(root))):
                raise SessionError(
                    f"{p}: a link to {real}, outside the sessions folder {root}; only files "
                    "inside it are read"
                )
            info = os.lstat(real)
    except FileNotFoundError:
        raise SessionError(f"{p}: no such {what}") from None
    except OSError as exc:
        raise SessionError(f"{p}: cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise SessionError(f"{p}: {_kind(info.st_mode)}, not a regular file")
    return real


def read_regular_file(
    path: str | os.PathLike,
    folder: str | os.PathLike | None = None,
    what: str = "file",
    max_bytes: int = MAX_DOCUMENT_BYTES,
) -> bytes:
    """The bytes of ``path``, read only if :func:`checked_path` accepts it and within ``max_bytes``.

    Raises:
        SessionError: Refused by :func:`checked_path`, changed into something else meanwhile,
            or larger than ``max_bytes``.
    """
    p = Path(path)
    real = checked_path(p, folder, what)
    flags = os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(real, flags)
    except OSError as exc:
        raise SessionError(f"{p}: cannot be opened ({exc.strerror})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise SessionError(f"{p}: {_kind(info.st_mode)}, not a regular file")
        if info.st_size > max_bytes:
            raise SessionError(f"{p}: {info.st_size} bytes; at most {max_bytes} are read")
        with os.fdopen(os.dup(fd), "rb") as handle:
            data = handle.read(max_bytes + 1)
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise SessionError(f"{p}: more than {max_bytes} bytes; at most {max_bytes} are read")
    return data
