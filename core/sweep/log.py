"""The sweep's JSON-lines log: one :class:`SweepRecord` per line, appended as results arrive.

Each line is flushed and fsynced before the next result is taken, so an interrupted sweep
(Ctrl-C, a lost machine) keeps every finished trial and ``--resume`` skips them. A last line
cut off mid-write is ignored when reading; every other line must be a record.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import IO

import msgspec

from core.errors import InputError
from core.sweep.trial import SweepRecord, Trial

_DECODER = msgspec.json.Decoder(SweepRecord)


def read_log(path: Path) -> dict[str, SweepRecord]:
    """The records of the log at ``path`` by trial key (later lines win); empty if absent.

    Raises:
        InputError: A line other than a cut-off last one is not a record.
    """
    if not path.exists():
        return {}
    lines = path.read_bytes().split(b"\n")
    records: dict[str, SweepRecord] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = _DECODER.decode(line)
        except msgspec.DecodeError as exc:
            if number == len(lines) or (number == len(lines) - 1 and not lines[-1]):
                break  # the last write was cut off: that trial simply runs again
            raise InputError(f"{path}:{number}: not a sweep record ({exc})") from None
        records[record.key] = record
    return records


def check_matches(path: Path, held: dict[str, SweepRecord], trials: list[Trial]) -> None:
    """Refuse to resume from a log written for other trials (another seed or range).

    Raises:
        InputError: A logged key's seed or perturbation differs from this sweep's trial.
    """
    by_key = {t.key: t for t in trials}
    for key, record in held.items():
        trial = by_key.get(key)
        if trial is None:
            continue
        if record.seed != trial.seed or record.perturbation != _json(trial.perturbation):
            raise InputError(f"{path}: trial {key!r} was logged with seed {record.seed} and "
                             f"perturbation {record.perturbation}, but this sweep has seed "
                             f"{trial.seed} and {trial.perturbation}; use another --log")


def _json(value: object) -> object:
    """``value`` as it reads back from JSON (tuples become lists)."""
    return msgspec.json.decode(msgspec.json.encode(value))


class SweepLog:
    """Appends records to a JSON-lines file, one fsynced line each.

    Args:
        path: The log file.
        resume: Keep the lines already there; without it an existing non-empty log is an
            error rather than overwritten.

    Raises:
        InputError: The log exists and holds records but ``resume`` is False.
    """

    def __init__(self, path: str | os.PathLike, resume: bool) -> None:
        self.path = Path(path)
        self.held = read_log(self.path) if resume else {}
        if not resume and self.path.exists() and self.path.stat().st_size > 0:
            raise InputError(f"{self.path}: the log already holds results; pass --resume to "
                             "continue it, or give another --log")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if resume and self.path.exists():
            self._end_cut_line()
        self._file: IO[bytes] = self.path.open("ab")

    def _end_cut_line(self) -> None:
        """Drop a last line cut off mid-write (its trial runs again), so appends stay valid."""
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with self.path.open("r+b") as f:
                f.truncate(data.rfind(b"\n") + 1)

    def append(self, record: SweepRecord) -> None:
        """Write ``record`` as one line and force it to disk."""
        self._file.write(msgspec.json.encode(record) + b"\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        """Close the file."""
        self._file.close()
