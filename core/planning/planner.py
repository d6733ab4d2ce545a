"""The fixture planner: the paper's Algorithm 1 made buildable.

Pipeline (README "Fixture planning"; docs/architecture.md maps it to the paper):

1. resample the desired shape S* to a uniform arc-length step;
2. signed curvature, spline-smoothed and averaged (:mod:`core.planning.curvature`);
3. initial fixtures at bend apexes (:mod:`core.planning.bends`), strongest turn first, each
   kept only if it satisfies the spacing constraint C(d) against those already kept;
4. spans whose sag exceeds the limit are split by evenly spaced ``sag`` fixtures (the paper only
   checks C(d); a layout that users can build must satisfy it);
5. extra ``shape_error`` fixtures by the greedy shape cost until J_s <= J_s*, each the point of
   largest deviation of the costliest span that keeps C(d) and lowers J_s;
6. (beyond the paper) on a rod span model the supports moved along the shape to lower the
   rod's J_s (:mod:`core.planning.beam_spans`); with ``count_on_rod`` steps 5-6 are repeated
   at half the chord threshold while the rod's J_s stays above J_s*.

C(d): every two supports (fixtures and the shape's two ends, which a gripper or the assistive
fixture holds) at least the gripper size l_g apart, and every chord between consecutive supports
short enough that its sag stays within the limit J_d.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from core.errors import ShapeError
from core.planning.beam_spans import rod_tangents, start_tangent
from core.planning.bends import BendApex, find_bend_apexes, smoothing_noise_gain
from core.planning.curvature import (
    CurvatureResult,
    curvature_profile,
    robust_sigma,
    roc_from_curvature,
)
from core.planning.layout import CurvatureProfile, Layout
from core.planning.openings import end_holder_at, fixtures_at_supports, start_holder_at
from core.planning.optimal import optimal_supports, support_reasons
from core.planning.params import (
    ROD_SPAN_MODELS,
    SPAN_SLACK,
    PlanParams,
    check_shape_bounds,
)
from core.planning.rod_placement import Placement, rod_placement
from core.planning.sag import SagModel, sag_model_for
from core.planning.shape_cost import chord_deviation, span_cost
from core.shape.curve import find_self_intersection, jitter_loop, resample, validate_curve

#: Candidates of one span tried for a cost decrease before the span is given up.
_CANDIDATES_PER_SPAN = 24


@dataclass
class _Supports:
    """Mutable support set used while planning: sample indices (ends included) and reasons."""

    points: np.ndarray
    step: float
    min_gap_m: float
    max_span_m: float
    index: list[int] = field(default_factory=list)
    reason: dict[int, str] = field(default_factory=dict)

    def sorted(self) -> np.ndarray:
        return np.array(sorted(self.index), dtype=int)

    def gap_ok(self, candidates: np.ndarray) -> np.ndarray:
        """Whether each candidate sample is at least the gripper size from every support."""
        sup = self.points[np.asarray(self.index, dtype=int)]
        d = np.linalg.norm(self.points[candidates][:, None, :] - sup[None, :, :], axis=2)
        return d.min(axis=1) >= self.min_gap_m

    def chord(self, i: int, j: int) -> float:
        return float(np.linalg.norm(self.points[j] - self.points[i]))

    def add(self, i: int, reason: str) -> None:
        self.index.append(int(i))
        self.reason[int(i)] = reason


def plan_fixtures(points: np.ndarray, params: PlanParams | None = None) -> Layout:
    """Plan a fixture layout for a desired shape.

    Args:
        points: The desired shape S* as an open polyline in the board frame, in [m].  # (N, 2)
        params: Planner parameters; defaults suit a 1 m USB cable.

    Returns:
        The frozen layout, fixtures ordered along the shape.

    Raises:
        ShapeError: The shape is not a usable open curve (see :func:`validate_curve`).
    """
    params = params or PlanParams()
    t0 = time.perf_counter()
    clean = validate_curve(points, "shape")
    check_shape_bounds(clean, params.step)
    shape = resample(clean, params.step)
    step = float(np.linalg.norm(np.diff(shape, axis=0), axis=1).mean())
    n = shape.shape[0]
    arc = np.arange(n, dtype=float) * step
    held = params.span_model == "beam_held"

    curv, apexes = _bends(shape, step, params)
    sag_model = sag_model_for(params)
    d_max = sag_model.max_span(params.sag_limit)
    place = _place_optimal if params.method == "optimal" else _place_greedy

    def placed_with(p: PlanParams) -> Placement:
        return place(shape, step, apexes, sag_model=sag_model, d_max=d_max, params=p)

    placed = placed_with(params)
    supports, reasons, cost, tangents = placed.supports, placed.reasons, placed.cost, None
    if params.span_model in ROD_SPAN_MODELS and supports.size > 2:
        placed, (supports, reasons, cost) = rod_placement(shape, step, placed, placed_with,
                                                           d_max=d_max, params=params,
                                                           apexes=apexes)
        tangents = rod_tangents(shape[supports], start_tangent(shape) if held else None)
    warnings = list(placed.warnings)
    converged = placed.converged
    if tangents is not None:
        converged = cost <= params.cost_threshold
        if not converged:
            warnings.append(f"beam shape cost {cost:.3g} m^2 stays above the threshold "
                            f"{params.cost_threshold:g} m^2 after the supports were moved")
    cost_history = placed.history

    fixtures = fixtures_at_supports(shape, arc, supports, reasons, curv.kappa_smoothed,
                                    support_tangents=tangents)
    chords = np.linalg.norm(np.diff(shape[supports], axis=0), axis=1)
    return Layout(
        points=shape,
        length=float(arc[-1]),
        params=params,
        curvature=CurvatureProfile(
            arc_length=arc,
            raw=roc_from_curvature(curv.kappa_raw),
            smoothed=roc_from_curvature(curv.kappa_smoothed),
            extrema=tuple(sorted(a.index for a in apexes)),
        ),
        fixtures=fixtures,
        shape_cost=cost,
        converged=converged,
        max_span=float(chords.max()),
        warnings=tuple(warnings),
        plan_s=time.perf_counter() - t0,
        cost_history=tuple(cost_history),
        end_holder=end_holder_at(shape, arc, supports, tangents) if params.end_holder else None,
        start_holder=(start_holder_at(shape, arc, supports, tangents, fixtures)
                      if params.start_on_rod else None),
    )


def _bends(shape: np.ndarray, step: float,
           params: PlanParams) -> tuple[CurvatureResult, list[BendApex]]:
    """The curvature profile of the resampled shape and its bend apexes (steps 2-3).

    Raises:
        ShapeError: The smoothed shape crosses itself in a loop (:func:`_check_crossing`).
    """
    curv = curvature_profile(shape, step, params.window, params.passes)
    _check_crossing(curv.spline_points, step)
    sigma_s = robust_sigma(curv.kappa_spline - curv.kappa_smoothed) * smoothing_noise_gain(
        params.window, params.passes
    )
    return curv, find_bend_apexes(curv.kappa_smoothed, step, sigma_s)


def _place_greedy(shape: np.ndarray, step: float, apexes: list[BendApex], *,
                  sag_model: SagModel, d_max: float, params: PlanParams) -> Placement:
    """The paper's Algorithm 1: bend apexes, sag splits, then greedy shape-error fixtures."""
    n = shape.shape[0]
    arc = np.arange(n, dtype=float) * step
    warnings: list[str] = []
    sup = _Supports(shape, step, params.gripper, d_max * (1.0 + SPAN_SLACK))
    sup.add(0, "end")
    sup.add(n - 1, "end")
    for apex in apexes:
        if sup.gap_ok(np.array([apex.index]))[0]:
            sup.add(apex.index, "curvature")
        else:
            warnings.append(
                f"bend apex at s={arc[apex.index]:.3f} m dropped: closer than the gripper size "
                f"{params.gripper:g} m to another support"
            )
    warnings += _split_sagging_spans(sup, arc, sag_model, params)
    cost_history, converged, why = _add_shape_error_fixtures(sup, params)
    if not converged:
        warnings.append(
            f"shape cost {cost_history[-1]:.3g} m^2 stays above the threshold "
            f"{params.cost_threshold:g} m^2: {why}"
        )
    return Placement(sup.sorted(), sup.reason, cost_history[-1], cost_history, converged,
                      warnings)


def _place_optimal(shape: np.ndarray, step: float, apexes: list[BendApex], *,
                   sag_model: SagModel, d_max: float, params: PlanParams) -> Placement:
    """Dynamic programming (:mod:`core.planning.optimal`); greedy where C(d) has no solution."""
    found = optimal_supports(shape, step, params.gripper, d_max * (1.0 + SPAN_SLACK),
                             params.cost_threshold)
    if found.supports is None:
        greedy = _place_greedy(shape, step, apexes, sag_model=sag_model, d_max=d_max,
                               params=params)
        note = (f"no chain of supports satisfies C(d) (gripper size {params.gripper:g} m, "
                f"longest span {d_max:.3f} m for the sag limit); the greedy layout is returned"
                if found.complete else f"{found.warnings[0]}; none reached the end, so the "
                "greedy layout is returned")
        return greedy._replace(warnings=[note, *greedy.warnings])
    warnings = list(found.warnings)
    if not found.converged and found.complete:
        warnings.append(
            f"shape cost {found.cost:.3g} m^2 stays above the threshold "
            f"{params.cost_threshold:g} m^2: it is the least any layout satisfying C(d) reaches "
            f"(gripper size {params.gripper:g} m, longest span {d_max:.3f} m)"
        )
    reasons = support_reasons(shape, found.supports, apexes, d_max * (1.0 + SPAN_SLACK))
    placed = Placement(found.supports, reasons, found.cost, list(found.history),
                        found.converged, warnings)
    if found.complete:
        return placed
    # The work bound stopped the search: the paper's greedy layout is the fallback wherever
    # it is better by the same objective (fewest fixtures reaching J_s*, then the least J_s).
    greedy = _place_greedy(shape, step, apexes, sag_model=sag_model, d_max=d_max, params=params)
    if _rank(greedy) < _rank(placed):
        return greedy._replace(warnings=[*warnings, "the greedy layout is better than the best "
                                         "the bounded search found and is returned",
                                         *greedy.warnings])
    return placed


def _rank(placed: Placement) -> tuple[int, int, float]:
    """The optimal method's objective as a sort key: converged, then fixtures, then J_s."""
    if placed.converged:
        return (0, len(placed.supports), placed.cost)
    return (1, 0, placed.cost)


def _check_crossing(smooth: np.ndarray, step: float) -> None:
    """Refuse a shape whose smoothed, resampled form crosses itself in a loop (not jitter).

    The planner works on the resampled shape; its smoothing spline (at the drawing's own
    noise level) removes the wobble of a hand-drawn stroke, so what still crosses itself over
    more than :func:`jitter_loop` is a loop the cable would have to make.
    """
    crossing = find_self_intersection(smooth, jitter_loop(step, step * (len(smooth) - 1)))
    if crossing is not None:
        x, y = crossing.point
        raise ShapeError(
            f"shape: crosses itself near ({x:.4g}, {y:.4g}) m, between s = "
            f"{crossing.i * step:.3f} m and s = {crossing.j * step:.3f} m along it (a loop; the "
            "cable must not cross itself)")


def _sag_split(sup: _Supports, a: int, b: int, extra: tuple[int, ...] = ()) -> list[int] | None:
    """Sag fixtures for span (a, b): the fewest evenly spaced inner samples that do it.

    They bring every chord within the sag limit while keeping the gripper spacing. Returns []
    if the span already complies, None if no split can.

    ``extra`` are supports about to be added, which the new points must also keep clear of.
    """
    if sup.chord(a, b) <= sup.max_span_m:
        return []
    for inner in range(1, int((b - a) * sup.step / sup.min_gap_m) + 1):
        cut = np.rint(np.linspace(a, b, inner + 2)).astype(int)
        if np.unique(cut).size != cut.size:
            return None
        if np.linalg.norm(np.diff(sup.points[cut], axis=0), axis=1).max() > sup.max_span_m:
            continue
        new = cut[1:-1]
        others = sup.points[np.r_[np.asarray(sup.index, dtype=int), np.asarray(extra, dtype=int)]]
        d_old = np.linalg.norm(sup.points[new][:, None] - others[None], axis=2).min(axis=1)
        d_new = np.linalg.norm(np.diff(sup.points[new], axis=0), axis=1)
        if d_old.min() >= sup.min_gap_m and (d_new.size == 0 or d_new.min() >= sup.min_gap_m):
            return [int(i) for i in new]
    return None


def _split_sagging_spans(sup: _Supports, arc: np.ndarray, sag_model, params: PlanParams) -> list:
    """Split every span whose chord is beyond the sag limit with evenly spaced fixtures."""
    warnings = []
    supports = sup.sorted()
    for a, b in zip(supports[:-1], supports[1:], strict=True):
        split = _sag_split(sup, int(a), int(b))
        if split is None:
            sag_mm = float(sag_model.sag(sup.chord(int(a), int(b)))) * 1e3
            warnings.append(
                f"span from s={arc[a]:.3f} m to s={arc[b]:.3f} m sags {sag_mm:.1f} mm "
                f"> limit {params.sag_limit * 1e3:.1f} mm and cannot be split without breaking the "
                f"gripper size {params.gripper:g} m (binding constraint: gripper vs sag)"
            )
            continue
        for i in split:
            sup.add(i, "sag")
    return warnings


def _add_shape_error_fixtures(sup: _Supports, params: PlanParams) -> tuple[list[float], bool, str]:
    """Greedy shape-cost fixtures; returns the J_s history, convergence and the binding reason.

    Each step takes the costliest open span and tries its samples by decreasing deviation from
    the chord; the first that keeps the gripper spacing, whose sub-spans can be kept within the
    sag limit (by ``sag`` fixtures where needed) and that lowers the cost is added. A span with
    no such sample is closed. Every step adds a fixture or closes a span, so the loop ends.
    """
    pts, step = sup.points, sup.step
    supports = sup.sorted()
    costs = {
        (int(a), int(b)): span_cost(pts, int(a), int(b), step)
        for a, b in zip(supports[:-1], supports[1:], strict=True)
    }
    history = [sum(costs.values())]
    closed: dict[tuple[int, int], str] = {}
    while history[-1] > params.cost_threshold:
        open_spans = [span for span in costs if span not in closed]
        if not open_spans:
            return history, False, "no feasible point left (" + "; ".join(
                sorted(set(closed.values()))) + ")"
        span = max(open_spans, key=costs.__getitem__)
        a, b = span
        inner = np.arange(a + 1, b)
        gap = sup.gap_ok(inner) if inner.size else np.zeros(0, dtype=bool)
        dev = chord_deviation(pts, a, b)[1:-1]
        ranked = inner[gap][np.argsort(-dev[gap], kind="stable")][:_CANDIDATES_PER_SPAN]
        chosen = None
        for i in (int(k) for k in ranked):
            left = _sag_split(sup, a, i, extra=(i,))
            right = _sag_split(sup, i, b, extra=(i, *(left or ())))
            if left is None or right is None:
                continue
            cuts = [a, *left, i, *right, b]
            sub = {(p, q): span_cost(pts, p, q, step) for p, q in zip(cuts[:-1], cuts[1:],
                                                                       strict=True)}
            if sum(sub.values()) < costs[span]:
                chosen = (i, left + right, sub)
                break
        if chosen is None:
            closed[span] = (
                f"gripper size {params.gripper:g} m leaves no room"
                if not gap.any()
                else f"the sag limit {params.sag_limit:g} m and gripper size conflict"
                if ranked.size
                else "no remaining point lowers the cost"
            )
            continue
        i, sag_points, sub = chosen
        del costs[span]
        costs.update(sub)
        sup.add(i, "shape_error")
        for k in sag_points:
            sup.add(k, "sag")
        history.append(sum(costs.values()))
    return history, True, ""
