"""Frozen records of what happened during a routing run, for the report and the log."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

from core import validate
from core.errors import ParameterError

EventKind = Literal[
    "setup",
    "skill",
    "perception_fallback",
    "perception_carried",
    "grasp_missed",
    "clip_error",
    "planning_failed",
    "simulation_diverged",
    "clipped",
    "fixture_failed",
    "released",
    "handover",
    "levelled",
    "drawn_taut",
    "straightened",
    "unseated",
    "gave_way",
]
EVENT_KINDS: tuple[str, ...] = get_args(EventKind)


@dataclass(frozen=True)
class RouteEvent:
    """One event of a routing run.

    Attributes:
        time_s: Simulated time of the event, in [s].
        kind: What happened (one of :data:`EVENT_KINDS`).
        fixture: Id of the fixture being worked on (``F1`` ...), or None before and after.
        attempt: Attempt number at that fixture, from 1 (0 outside a fixture).
        detail: One human-readable line.
    """

    time_s: float
    kind: EventKind
    fixture: str | None
    attempt: int
    detail: str

    def __post_init__(self) -> None:
        validate.non_negative("event time_s", self.time_s)
        if self.kind not in EVENT_KINDS:
            raise ParameterError(f"event kind must be one of {EVENT_KINDS}, got {self.kind!r}")
        validate.at_least("event attempt", self.attempt, 0)

    def to_dict(self) -> dict:
        """JSON form of the event."""
        return {
            "time_s": round(float(self.time_s), 4),
            "kind": self.kind,
            "fixture": self.fixture,
            "attempt": int(self.attempt),
            "detail": self.detail,
        }
