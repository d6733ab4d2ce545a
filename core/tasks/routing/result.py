"""The outcome of a routing run and its JSON document."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from core.tasks.events import RouteEvent
from core.tasks.recording import RouteRecording
from core.tasks.routing.perceiver import PerceptionStats
from core.tasks.shape_error import ShapeErrorResult


@dataclass(frozen=True)
class RouteResult:
    """The outcome of :meth:`Router.run`, scored afterwards by the simulator's truth.

    Attributes:
        fixtures: Number of planned fixtures.
        clipped: Per planned fixture, whether the cable is seated in it at the end (the
            simulator's seat test).
        success: Every fixture clipped and the run finished.
        shape_error: Final cable (after release) against the desired shape.
        sim_time_s: Simulated time of the run, in [s].
        wall_time_s: Wall time of the run, setup included, in [s].
        events: What happened, in order.
        recording: The sampled run, if one was kept.
        cable_xy: The cable's vertices at the end, board plane, in [m].  # (V, 2)
        perception: What the run's perception did.
        believed_clipped: Per planned fixture, whether the router believed it clipped (the
            skill's Success, or S_t seen in the seat).
        seed: The run's seed.
        features: The additions beyond the paper that were on.
    """

    fixtures: int
    clipped: tuple[bool, ...]
    success: bool
    shape_error: ShapeErrorResult
    sim_time_s: float
    wall_time_s: float
    events: tuple[RouteEvent, ...]
    recording: RouteRecording | None = None
    cable_xy: np.ndarray | None = None
    perception: PerceptionStats = PerceptionStats()
    believed_clipped: tuple[bool, ...] = ()
    seed: int = 0
    features: tuple[str, ...] = ()

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall time."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0.0 else math.nan

    def to_dict(self) -> dict:
        """The ``clipwright route`` JSON document."""
        return {
            "fixtures": self.fixtures,
            "clipped": list(self.clipped),
            "success": self.success,
            "shape_error": self.shape_error.to_dict(),
            "sim_time": round(self.sim_time_s, 4),
            "wall_time": round(self.wall_time_s, 3),
            "seed": self.seed,
            "features": list(self.features),
            "believed_clipped": list(self.believed_clipped),
            "perception": self.perception.to_dict(),
            "truth": {"clipped": list(self.clipped), "shape_error": self.shape_error.to_dict()},
            "events": [e.to_dict() for e in self.events],
        }


class Progress(Protocol):
    """Where a run reports progress (a tqdm bar fits)."""

    def update(self, n: int = 1) -> object:
        """``n`` more fixtures done."""

    def set_postfix_str(self, s: str) -> object:
        """The current activity."""
