"""Bounded reading of a recording npz: shapes and types from the member headers, then the data.

``numpy.load`` inflates a member as soon as it is indexed, so a small file can claim gigabytes
(a 1 MB npz of zeros inflates a thousandfold). Here each member's ``.npy`` header is read first
(:func:`numpy.lib.format.read_array_header_1_0` / ``_2_0``, which inflate only the header's few
bytes), every dimension and the total size are checked against :class:`RecordingBounds`, and
only then are the known members loaded, with ``allow_pickle=False``.
"""

from __future__ import annotations

import math
import os
import stat
import zipfile
from pathlib import Path
from typing import NamedTuple

import numpy as np

from core.errors import RecordingError
from core.recording.schema import FIELD_BY_NAME, RecordingBounds

_HEADER_READERS = {
    (1, 0): np.lib.format.read_array_header_1_0,
    (2, 0): np.lib.format.read_array_header_2_0,
}
_KINDS = {"f": "fc", "i": "iu", "b": "b", "U": "U"}


class MemberHeader(NamedTuple):
    """One npz member as its header describes it (nothing inflated)."""

    shape: tuple[int, ...]
    dtype: np.dtype

    @property
    def nbytes(self) -> int:
        """Inflated size of the array, in bytes."""
        return math.prod(self.shape) * self.dtype.itemsize


def read_headers(path: Path, bounds: RecordingBounds) -> dict[str, MemberHeader]:
    """Every ``.npy`` member's shape and dtype, read from its header only.

    Raises:
        RecordingError: Not a regular readable zip, too many members, or a header numpy cannot
            read without pickling.
    """
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise RecordingError(f"{path}: no such recording") from None
    if not stat.S_ISREG(mode):
        raise RecordingError(f"{path}: a recording must be a regular file")
    try:
        with zipfile.ZipFile(path) as archive:
            names = [n for n in archive.namelist() if n.endswith(".npy")]
            if len(names) > bounds.max_members:
                raise RecordingError(f"{path}: {len(names)} arrays in the npz; at most "
                                     f"{bounds.max_members} are accepted")
            return {name[:-4]: _member_header(archive, name, path) for name in names}
    except (OSError, zipfile.BadZipFile, EOFError) as exc:
        raise RecordingError(f"{path}: not a readable npz recording ({exc})") from None


def _member_header(archive: zipfile.ZipFile, name: str, path: Path) -> MemberHeader:
    with archive.open(name) as member:
        try:
            version = np.lib.format.read_magic(member)
            reader = _HEADER_READERS.get(version)
            if reader is None:
                raise RecordingError(f"{path}: array {name!r} has npy format {version}; "
                                     f"valid: {sorted(_HEADER_READERS)}")
            shape, _fortran, dtype = reader(member)
        except ValueError as exc:
            raise RecordingError(
                f"{path}: array {name!r} has no valid npy header ({exc})") from None
    if dtype.hasobject:
        raise RecordingError(f"{path}: array {name!r} holds Python objects; recordings hold "
                             "numbers and text only")
    return MemberHeader(tuple(int(s) for s in shape), dtype)


def check_headers(path: Path, headers: dict[str, MemberHeader], bounds: RecordingBounds) -> None:
    """Refuse members of the wrong rank or type, dimensions over the bounds, or too many bytes.

    Only members of the schema are checked and counted; others are never loaded.

    Raises:
        RecordingError: Naming the array, its shape and the bound it exceeds.
    """
    total = 0
    for name, header in headers.items():
        spec = FIELD_BY_NAME.get(name)
        if spec is None:
            continue
        if len(header.shape) != len(spec.dims):
            raise RecordingError(f"{path}: {name} must have {len(spec.dims)} dimensions "
                                 f"{spec.dims}, got shape {header.shape}")
        if header.dtype.kind not in _KINDS[spec.kind]:
            raise RecordingError(f"{path}: {name} must be of kind {spec.kind!r}, got "
                                 f"{header.dtype}")
        if header.dtype.kind == "U" and header.dtype.itemsize // 4 > bounds.max_text_chars:
            raise RecordingError(f"{path}: {name} holds text of {header.dtype.itemsize // 4} "
                                 f"characters; at most {bounds.max_text_chars} are accepted")
        for size, dim in zip(header.shape, spec.dims, strict=True):
            if isinstance(dim, str):
                what, bound = bounds.dim_bound(dim)
                if size > bound:
                    raise RecordingError(f"{path}: {name} has {size} {what}; at most {bound} "
                                         "are accepted")
        total += header.nbytes
    if total > bounds.max_bytes:
        raise RecordingError(f"{path}: the arrays would inflate to {total / 2**20:.0f} MiB; at "
                             f"most {bounds.max_bytes / 2**20:.0f} MiB are accepted")


def load_arrays(path: str | os.PathLike, bounds: RecordingBounds | None = None
                ) -> dict[str, np.ndarray]:
    """The schema's arrays of the npz at ``path``, after the header checks.

    Raises:
        RecordingError: See :func:`read_headers` and :func:`check_headers`.
    """
    p = Path(path)
    bounds = bounds or RecordingBounds()
    headers = read_headers(p, bounds)
    check_headers(p, headers, bounds)
    wanted = [name for name in headers if name in FIELD_BY_NAME]
    try:
        with np.load(p, allow_pickle=False) as data:
            return {name: data[name] for name in wanted}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise RecordingError(f"{p}: not a readable npz recording ({exc})") from None
