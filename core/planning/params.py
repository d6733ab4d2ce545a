"""Parameters of the fixture planner (the paper's Algorithm 1), in SI units, and their bounds.

Every planner input has a closed range, stated once here in :data:`BOUNDS` and enforced by
:class:`PlanParams` and :func:`check_shape_bounds`. The command line, session loading and the
workbench's sliders read the same table, so they cannot disagree. Why the ranges are what they
are (a harness board is at most a few metres; a clip is placed to about a millimetre):

- ``step`` 10 um .. 10 cm: finer than any clip can be placed, coarser than the gripper;
  together with :data:`MAX_SAMPLES` it bounds the memory and time of one plan.
- ``window`` 1 .. 501 samples and ``passes`` 0 .. 50: the moving average's support is about
  ``passes * window`` samples; beyond these it smooths away every bend of any drawing.
- ``gripper`` 1 mm .. 2 m: from tweezers to the widest two-arm cell.
- ``sag_limit`` 10 um .. 0.5 m; ``linear_density`` 0.1 g/m (a fine signal wire) .. 20 kg/m
  (a heavy battery cable); ``bending_stiffness`` 1e-8 .. 1e4 N m^2 (a thread .. a steel bar).
- ``cost_threshold`` 0 .. 100 m^2: J_s is length times mean deviation, so 100 m^2 is 1 m off
  over a 100 m shape, beyond anything a board can hold.
- ``scale`` 1 um .. 100 m per input unit (SVG user units, image pixels).
- shape: coordinates within +-100 m, an extent of at least 1 mm (below that, a drawing read at
  the wrong scale, planned "converged" with no fixture), and at most :data:`MAX_SAMPLES`
  samples after resampling (shape length / step), checked before any work is done.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from core import validate
from core.errors import ParameterError, ShapeError

GRAVITY_M_S2 = 9.81
METHODS: tuple[str, ...] = ("optimal", "greedy")
"""Placement methods: ``optimal`` (dynamic programming) and ``greedy`` (the paper's Alg. 1)."""
SPAN_MODELS: tuple[str, ...] = ("chord", "beam", "beam_held")
"""Span models of the shape cost: ``chord`` (the paper's taut segments, eq. 3), ``beam``
(an elastic rod through pin supports, :mod:`core.planning.beam_spans`) and ``beam_held``
(that rod with its start held along the shape's start tangent, as by a direction-holding
assistive fixture at the shape's start)."""
ROD_SPAN_MODELS: tuple[str, ...] = ("beam", "beam_held")
"""The span models that plan on the elastic rod (:mod:`core.planning.beam_spans`)."""


class Bound(NamedTuple):
    """A closed range ``[lo, hi]`` of one planner input, in ``unit``."""

    lo: float
    hi: float
    unit: str

    def text(self) -> str:
        """The range as a message would say it, e.g. ``1..501 samples``."""
        return f"{self.lo:g}..{self.hi:g}" + (f" {self.unit}" if self.unit else "")


MAX_SAMPLES = 200_000
"""Most samples a resampled shape may have (its length / step)."""

#: How far in from the shape's ends a planned holder may stand (``end_holder``,
#: ``start_on_rod``), in [m]: the free tail past the end holder is then at most about the
#: leader's grasp past a clip (0.07 m) plus a centimetre, a length the leader lays straight
#: along the holder's axis before it lets go; the start's lead-in is laid straight through its
#: holder from the reserve.
HOLDER_RANGE_M = 0.08

#: How often ``count_on_rod`` halves the chord threshold, down to a sixteenth of J_s*: a bound
#: on the work, as each halving plans the layout again.
COUNT_ON_ROD_HALVINGS = 4

#: Relative slack on the sag limit so a span exactly at d_max is not split for rounding.
SPAN_SLACK = 1e-9

BOUNDS: MappingProxyType[str, Bound] = MappingProxyType({
    "step": Bound(1e-5, 0.1, "m"),
    "window": Bound(1, 501, "samples"),
    "passes": Bound(0, 50, ""),
    "gripper": Bound(1e-3, 2.0, "m"),
    "sag_limit": Bound(1e-5, 0.5, "m"),
    "linear_density": Bound(1e-4, 20.0, "kg/m"),
    "bending_stiffness": Bound(1e-8, 1e4, "N m^2"),
    "cost_threshold": Bound(0.0, 100.0, "m^2"),
    "scale": Bound(1e-6, 100.0, "m per unit"),
    "sag_table_span": Bound(1e-4, 100.0, "m"),
    "sag_table_sag": Bound(0.0, 100.0, "m"),
    "sag_table_rows": Bound(2, 1000, "rows"),
    "coordinate": Bound(-100.0, 100.0, "m"),
    "extent": Bound(1e-3, 200.0, "m"),
    "samples": Bound(3, MAX_SAMPLES, "samples"),
})
"""Name -> closed range of every planner input (see the module docstring for why)."""

_INTEGERS = frozenset({"window", "passes"})


def check_bound(name: str, value: object) -> float | int:
    """``value`` checked against ``BOUNDS[name]``; integers stay integers.

    Raises:
        ParameterError: Not a number, not finite, not an integer where one is needed, or out of
            range; the message says the range.
    """
    bound = BOUNDS[name]
    if name in _INTEGERS:
        whole = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
        if isinstance(value, bool) or not whole or not bound.lo <= value <= bound.hi:
            raise ParameterError(f"{name} must be an integer in {bound.text()}, got {value!r}")
        return int(value)
    if isinstance(value, (bool, str, bytes)):
        raise ParameterError(f"{name} must be a number in {bound.text()}, got {value!r}")
    number = validate.finite(name, value)
    if not bound.lo <= number <= bound.hi:
        raise ParameterError(f"{name} must be in {bound.text()}, got {number:g}")
    return number


def check_shape_bounds(points: np.ndarray, step: float, source: str = "shape") -> None:
    """Refuse a shape outside the planner's bounds before any work is done on it.

    Args:
        points: Shape vertices in [m], board frame.  # (N, 2)
        step: The resampling step in [m].
        source: What the points came from, for messages.

    Raises:
        ShapeError: A coordinate beyond +-100 m, an extent below 1 mm, or more than
            :data:`MAX_SAMPLES` samples after resampling.
    """
    p = np.asarray(points, dtype=float)
    coord, extent, samples = BOUNDS["coordinate"], BOUNDS["extent"], BOUNDS["samples"]
    finite = np.isfinite(p)
    if not finite.all() or np.abs(p).max(initial=0.0) > coord.hi:
        worst = float(np.nanmax(np.where(finite, np.abs(p), np.inf), initial=0.0))
        raise ShapeError(
            f"{source}: coordinates must be finite and within +-{coord.hi:g} m, got {worst:g}")
    size = float(np.ptp(p, axis=0).max()) if p.size else 0.0
    if size < extent.lo:
        raise ShapeError(
            f"{source}: the shape spans {size:.3g} m; at least {extent.lo:g} m is needed "
            "(check the scale)")
    length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    n = math.ceil(length / step) + 1
    if n > samples.hi:
        raise ShapeError(
            f"{source}: {length:.4g} m at step {step:g} m makes {n} samples; at most "
            f"{samples.hi:g} are allowed (use a step of at least {length / samples.hi:.3g} m)")


@dataclass(frozen=True)
class PlanParams:
    """Options of :func:`core.planning.planner.plan_fixtures`; defaults suit a 1 m USB cable.

    Every value is checked against :data:`BOUNDS`.

    Attributes:
        step: Arc-length step of the resampled shape, in [m].
        window: Moving-average window of the ROC smoothing, in samples.
        passes: How many times the moving average is applied.
        gripper: Minimum distance between two fixtures, the gripper size l_g, in [m].
        sag_limit: Maximum allowed midspan sag J_d between consecutive supports, in [m].
        linear_density: Cable mass per length, in [kg/m].
        bending_stiffness: Cable bending stiffness EI, in [N m^2].
        cost_threshold: Shape cost J_s* at which extra fixtures stop, in [m^2]; the default,
            4e-3, is a 4 mm mean deviation from the taut chords over a 1 m cable. With
            ``span_model="beam"`` the layout's convergence is judged on the rod's J_s.
        sag_table: Optional measured (span [m], sag [m]) pairs replacing beam theory.
        scale: Metres per input unit for images and SVG (unused for CSV/JSON in metres).
        method: ``optimal`` (dynamic programming) or ``greedy`` (the paper's Algorithm 1).
        span_model: ``chord`` (the paper's taut segments) or ``beam``: the supports placed by
            ``method`` are then moved along the shape to lower the shape cost of an elastic
            rod through them, which is the layout's J_s (:mod:`core.planning.beam_spans`);
            ``beam_held``: the same with the rod's start held along the shape's start tangent.
        end_holder: Plan an assistive holder at the shape's end (the layout's
            ``end_holder``). On a rod span model the descent places it up to
            :data:`HOLDER_RANGE_M` before the end, where the rod, run
            on straight past it, lies closest to the shape, with its axis along the rod's
            tangent there; on ``chord`` it stands at the end along the shape's end tangent.
        start_on_rod: Plan the start's assistive holder ``A0`` on the rod the same way (the
            layout's ``start_holder``): on the ``beam`` span model up to that far past the
            start, the lead-in running straight through it; on ``chord`` and ``beam_held``
            (which holds the rod's start where it is) it stands at the start.
        count_on_rod: On a rod span model, meet J_s* on the rod: while the rod's J_s after
            the supports were moved stays above ``cost_threshold``, the placement is repeated
            with the chord threshold halved (at most :data:`COUNT_ON_ROD_HALVINGS` times) and
            the layout of least rod J_s kept. The chords underrate a rod's bow past a bend, so
            a layout that meets J_s* on its chords can bow far from the shape as a rod.
        count_search: On a rod span model, where the rod's J_s (after ``count_on_rod``)
            still misses J_s*, compare every fixture count from the placement's up on the
            rod: the chords' least-J_s supports of each count and evenly spaced ones, each
            moved on the rod; the fewest fixtures that meet J_s* is kept, and where none
            does the layout stays (:mod:`core.planning.count_search`).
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
    method: str = "optimal"
    span_model: str = "chord"
    end_holder: bool = False
    start_on_rod: bool = False
    count_on_rod: bool = False
    count_search: bool = False

    def __post_init__(self) -> None:
        for name in ("step", "window", "passes", "gripper", "sag_limit", "linear_density",
                     "bending_stiffness", "cost_threshold", "scale"):
            object.__setattr__(self, name, check_bound(name, getattr(self, name)))
        if self.method not in METHODS:
            raise ParameterError(f"method must be one of {list(METHODS)}, got {self.method!r}")
        if self.span_model not in SPAN_MODELS:
            raise ParameterError(
                f"span_model must be one of {list(SPAN_MODELS)}, got {self.span_model!r}")
        for name in ("end_holder", "start_on_rod", "count_on_rod", "count_search"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} must be true or false, got {getattr(self, name)!r}")
        if self.sag_table is not None:
            object.__setattr__(self, "sag_table", _checked_table(self.sag_table))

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
        """Inverse of :meth:`to_dict`; unknown keys are an error, missing ones take defaults.

        A document without ``method`` was written before the optimal method existed, so it
        was planned by (and replans with) ``greedy``.
        """
        if not isinstance(data, dict):
            raise ParameterError(f"plan parameters must be an object, got {type(data).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ParameterError(
                f"unknown plan parameters {unknown}; valid: {sorted(names)}"
            )
        kwargs = {"method": "greedy", **data}
        if kwargs.get("sag_table") is not None:
            table = kwargs["sag_table"]
            if not isinstance(table, (list, tuple)) or not all(
                    isinstance(r, (list, tuple)) for r in table):
                raise ParameterError("sag_table must be a list of [span, sag] pairs")
            kwargs["sag_table"] = tuple(tuple(r) for r in table)
        return cls(**kwargs)


def _checked_table(table: object) -> tuple[tuple[float, float], ...]:
    """A sag table as (span, sag) float pairs within the bounds."""
    rows_bound = BOUNDS["sag_table_rows"]
    try:
        rows = tuple((r[0], r[1]) for r in table if len(r) == 2)  # type: ignore[union-attr]
        if len(rows) != len(table):  # type: ignore[arg-type]
            raise TypeError
    except (TypeError, IndexError, KeyError):
        raise ParameterError("sag_table must be a list of (span, sag) pairs") from None
    if not rows_bound.lo <= len(rows) <= rows_bound.hi:
        raise ParameterError(f"sag_table needs {rows_bound.text()}, got {len(rows)}")
    return tuple((float(check_bound("sag_table_span", s)), float(check_bound("sag_table_sag", d)))
                 for s, d in rows)
