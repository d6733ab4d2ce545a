"""Parameters of the fixture planner (the paper's Algorithm 1), in SI units."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from core import validate

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class PlanParams:
    """Options of :func:`core.planning.planner.plan_fixtures`; defaults suit a 1 m USB cable.

    Attributes:
        step: Arc-length step of the resampled shape, in [m].
        window: Moving-average window of the ROC smoothing, in samples (>= 1).
        passes: How many times the moving average is applied (>= 0).
        gripper: Minimum distance between two fixtures, the gripper size l_g, in [m].
        sag_limit: Maximum allowed midspan sag J_d between consecutive supports, in [m].
        linear_density: Cable mass per length, in [kg/m].
        bending_stiffness: Cable bending stiffness EI, in [N m^2].
        cost_threshold: Shape cost J_s* at which extra fixtures stop, in [m^2]; the default,
            4e-3, is a 4 mm mean deviation from the taut chords over a 1 m cable.
        sag_table: Optional measured (span [m], sag [m]) pairs replacing beam theory.
        scale: Metres per input unit for images and SVG (unused for CSV/JSON in metres).
    """

    step: float = 0.005
    window: int = 9
    passes: int = 3
    gripper: float = 0.08
    sag_limit: float = 0.005
    linear_density: float = 0.03
    bending_stiffness: float = 6e-4
    cost_threshold: float = 4e-3
    sag_table: tuple[tuple[float, float], ...] | None = None
    scale: float = 0.001

    def __post_init__(self) -> None:
        validate.positive("step", self.step)
        validate.at_least("window", self.window, 1)
        validate.at_least("passes", self.passes, 0)
        validate.positive("gripper", self.gripper)
        validate.positive("sag_limit", self.sag_limit)
        validate.positive("linear_density", self.linear_density)
        validate.positive("bending_stiffness", self.bending_stiffness)
        validate.non_negative("cost_threshold", self.cost_threshold)
        validate.positive("scale", self.scale)
        if self.sag_table is not None:
            rows = tuple((float(s), float(d)) for s, d in self.sag_table)
            if len(rows) < 2:
                raise validate.ParameterError("sag_table needs at least 2 (span, sag) rows")
            for span, sag in rows:
                validate.positive("sag_table span", span)
                validate.non_negative("sag_table sag", sag)
            object.__setattr__(self, "sag_table", rows)

    def replace(self, **changes: object) -> PlanParams:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Every option as JSON-ready values."""
        out = dataclasses.asdict(self)
        out["sag_table"] = None if self.sag_table is None else [list(r) for r in self.sag_table]
        return out

    @classmethod
    def from_dict(cls, data: dict) -> PlanParams:
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise validate.ParameterError(
                f"unknown plan parameters {unknown}; valid: {sorted(names)}"
            )
        kwargs = dict(data)
        if kwargs.get("sag_table") is not None:
            kwargs["sag_table"] = tuple(tuple(r) for r in kwargs["sag_table"])
        return cls(**kwargs)
