"""The fixture layout: the planner's immutable result and its JSON form ``clipwright.layout/1``."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from core.atomic import write_atomic
from core.errors import InputError
from core.planning.params import PlanParams
from core.validate import frozen_array

SCHEMA = "clipwright.layout/1"
Reason = Literal["curvature", "shape_error", "sag"]
REASONS: tuple[str, ...] = ("curvature", "shape_error", "sag")


def clip_axis(opening: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """The unit normal of ``opening`` (2,) in the board plane on the side of ``direction`` (2,).

    A clip's axis is orthogonal to its opening u by construction; ``direction`` (the shape's
    local direction) only picks which of the two normals points along the shape.
    """
    u = np.asarray(opening, dtype=float)
    axis = np.array([u[1], -u[0]]) / max(float(np.linalg.norm(u)), 1e-300)
    return axis if float(axis @ np.asarray(direction, dtype=float)) >= 0.0 else -axis


@dataclass(frozen=True)
class Fixture:
    """One clip fixture on the board plane M.

    Attributes:
        id: Label ``F1``, ``F2``, ... in order along the shape.
        position: Fixture position psi on the shape, board frame, in [m].  # (2,)
        arc_length: Arc length of the position along the shape, in [m].
        opening: Unit opening direction u in the board plane.  # (2,)
        reason: Why it was placed: ``curvature``, ``shape_error`` or ``sag``.
    """

    id: str
    position: np.ndarray
    arc_length: float
    opening: np.ndarray
    reason: Reason

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", frozen_array(self.position))
        object.__setattr__(self, "opening", frozen_array(self.opening))
        if self.reason not in REASONS:
            raise InputError(
                f"fixture {self.id}: reason must be one of {REASONS}, got {self.reason!r}"
            )

    def to_dict(self) -> dict:
        """JSON form of the fixture."""
        return {
            "id": self.id,
            "position": [float(v) for v in self.position],
            "arc_length": float(self.arc_length),
            "opening": [float(v) for v in self.opening],
            "reason": self.reason,
        }


@dataclass(frozen=True)
class CurvatureProfile:
    """Radius of curvature along the shape, before and after smoothing.

    ROC is signed (positive for left turns) and capped at ``±roc_cap`` [m] where the shape is
    straight, since the true value diverges there and JSON has no infinity.

    Attributes:
        arc_length: Arc length of every sample, in [m].  # (N,)
        raw: Signed ROC of every vertex of the resampled shape, in [m].  # (N,)
        smoothed: Signed ROC after spline fit and moving-average passes, in [m].  # (N,)
        extrema: Sample indices of the bend apexes found in the smoothed curve.
    """

    arc_length: np.ndarray
    raw: np.ndarray
    smoothed: np.ndarray
    extrema: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        for name in ("arc_length", "raw", "smoothed"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))
        object.__setattr__(self, "extrema", tuple(int(i) for i in self.extrema))


@dataclass(frozen=True)
class Layout:
    """A planned fixture layout for one desired shape.

    Attributes:
        points: The resampled desired shape S*, board frame, in [m].  # (N, 2)
        length: Arc length of the shape, in [m].
        params: The parameters it was planned with.
        curvature: ROC profile along the shape.
        fixtures: Fixtures ordered by arc length.
        shape_cost: Final shape cost J_s, in [m^2].
        converged: Whether J_s reached the cost threshold.
        max_span: Longest distance between consecutive supports (ends included), in [m].
        warnings: Human-readable warnings (binding constraints, unmet threshold).
        plan_s: Wall time the planner took, in [s].
        cost_history: J_s after the initial fixtures and after each added fixture, in [m^2].
    """

    points: np.ndarray
    length: float
    params: PlanParams
    curvature: CurvatureProfile
    fixtures: tuple[Fixture, ...]
    shape_cost: float
    converged: bool
    max_span: float
    warnings: tuple[str, ...] = ()
    plan_s: float = 0.0
    cost_history: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", frozen_array(self.points))
        object.__setattr__(self, "fixtures", tuple(self.fixtures))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "cost_history", tuple(float(c) for c in self.cost_history))

    def fixture_tangent(self, fixture: Fixture) -> np.ndarray:
        """The clip's axis at ``fixture`` (2,): the unit tangent x' the cell and the skill use.

        It is the opening u turned by a right angle, oriented along increasing arc length (the
        side of the shape's direction around the fixture), so it is exactly orthogonal to u:
        the clip built in the cell (whose axis is z x u) and the skill's frame agree at any
        corner. One definition, used by the planner's opening and every consumer of a layout.
        """
        return clip_axis(fixture.opening, self._direction_at(fixture.arc_length))

    def _direction_at(self, s: float) -> np.ndarray:
        """The shape's central-difference direction at arc length ``s`` [m], (2,)."""
        arc = self.curvature.arc_length
        if arc.size != self.points.shape[0]:
            arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.points, axis=0),
                                                                 axis=1))])
        i = int(np.clip(np.searchsorted(arc, s), 1, self.points.shape[0] - 2))
        return self.points[i + 1] - self.points[i - 1]

    @property
    def fixture_positions(self) -> np.ndarray:
        """Fixture positions in [m], shape (F, 2)."""
        return np.array([f.position for f in self.fixtures]).reshape(-1, 2)

    def to_dict(self) -> dict:
        """The ``clipwright.layout/1`` JSON document."""
        return {
            "schema": SCHEMA,
            "shape": {"points": self.points.round(9).tolist(), "length": float(self.length)},
            "params": self.params.to_dict(),
            "curvature": {
                "arc_length": self.curvature.arc_length.round(9).tolist(),
                "raw": self.curvature.raw.round(9).tolist(),
                "smoothed": self.curvature.smoothed.round(9).tolist(),
                "extrema": list(self.curvature.extrema),
            },
            "fixtures": [f.to_dict() for f in self.fixtures],
            "shape_cost": float(self.shape_cost),
            "cost_history": list(self.cost_history),
            "converged": bool(self.converged),
            "max_span": float(self.max_span),
            "warnings": list(self.warnings),
            "timing": {"plan_s": float(self.plan_s)},
        }

    def to_json(self) -> str:
        """Serialise to JSON text."""
        return json.dumps(self.to_dict(), indent=1, allow_nan=False)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the JSON atomically to ``path``."""
        return write_atomic(path, self.to_json())

    @classmethod
    def from_dict(cls, data: dict) -> Layout:
        """Rebuild a layout from its JSON document; raises InputError when malformed."""
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            got = data.get("schema") if isinstance(data, dict) else type(data).__name__
            raise InputError(f"not a layout document: schema must be {SCHEMA!r}, got {got!r}")
        try:
            curv = data["curvature"]
            fixtures = tuple(
                Fixture(
                    id=str(f["id"]),
                    position=np.asarray(f["position"], dtype=float),
                    arc_length=float(f["arc_length"]),
                    opening=np.asarray(f["opening"], dtype=float),
                    reason=f["reason"],
                )
                for f in data["fixtures"]
            )
            return cls(
                points=np.asarray(data["shape"]["points"], dtype=float),
                length=float(data["shape"]["length"]),
                params=PlanParams.from_dict(data["params"]),
                curvature=CurvatureProfile(
                    arc_length=np.asarray(curv["arc_length"], dtype=float),
                    raw=np.asarray(curv["raw"], dtype=float),
                    smoothed=np.asarray(curv["smoothed"], dtype=float),
                    extrema=tuple(curv.get("extrema", ())),
                ),
                fixtures=fixtures,
                shape_cost=float(data["shape_cost"]),
                converged=bool(data["converged"]),
                max_span=float(data["max_span"]),
                warnings=tuple(data.get("warnings", ())),
                plan_s=float(data.get("timing", {}).get("plan_s", math.nan)),
                cost_history=tuple(data.get("cost_history", ())),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"malformed layout document: {exc}") from exc

    @classmethod
    def load(cls, path: str | os.PathLike) -> Layout:
        """Read a layout JSON file."""
        p = Path(path)
        try:
            return cls.from_dict(json.loads(p.read_text()))
        except FileNotFoundError:
            raise InputError(f"{p}: no such layout file") from None
        except json.JSONDecodeError as exc:
            raise InputError(f"{p}: not valid JSON ({exc})") from None
