"""The planner's rod step: a chord placement moved on the rod, its fixture count checked there.

On a rod span model (:data:`core.planning.params.ROD_SPAN_MODELS`) the placement of the
planner's method is moved along the shape to lower the rod's J_s
(:func:`core.planning.beam_spans.moved_on_rod`). Where the rod then misses J_s*,
``count_on_rod`` places again on the chords at lower thresholds, and ``count_search``
compares every fixture count on the rod (:mod:`core.planning.count_search`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from core.planning.beam_spans import moved_on_rod
from core.planning.bends import BendApex
from core.planning.count_search import Counted, OnRod, search_counts
from core.planning.params import COUNT_ON_ROD_HALVINGS, HOLDER_RANGE_M, SPAN_SLACK, PlanParams
from core.planning.shape_cost import shape_cost


class Placement(NamedTuple):
    """Supports chosen by one method: sorted sample indices (ends included) and why."""

    supports: np.ndarray
    reasons: dict[int, str]
    cost: float
    history: list[float]
    converged: bool
    warnings: list[str]


def rod_placement(shape: np.ndarray, step: float, placed: Placement,
                  placed_with: Callable[[PlanParams], Placement], *, d_max: float,
                  params: PlanParams, apexes: list[BendApex]
                  ) -> tuple[Placement, tuple[np.ndarray, dict, float]]:
    """The chord placement moved on the rod: the placement used and (supports, reasons, J_s).

    With ``count_on_rod``, while the rod's J_s stays above J_s* the placement is planned
    again (``placed_with``) with the chord threshold halved, and the one of least rod J_s is
    kept; its warnings say at which chord threshold it was placed. With ``count_search``, a
    rod still above J_s* then has every fixture count compared on the rod
    (:mod:`core.planning.count_search`).
    """
    held = params.span_model == "beam_held"
    # How far the planned holders may move in from the shape's ends (a held start stays).
    free_m = (HOLDER_RANGE_M * (params.start_on_rod and not held),
              HOLDER_RANGE_M * params.end_holder)

    def moved_supports(supports: np.ndarray, reasons: dict) -> tuple[np.ndarray, dict, float]:
        return moved_on_rod(shape, step, supports, reasons, min_gap_m=params.gripper,
                            max_span_m=d_max * (1.0 + SPAN_SLACK), held=held, free_m=free_m)

    def on_rod(p: Placement) -> tuple[np.ndarray, dict, float]:
        return moved_supports(p.supports, p.reasons)

    best, moved = placed, on_rod(placed)
    threshold = params.cost_threshold
    for _ in range(COUNT_ON_ROD_HALVINGS * params.count_on_rod):
        if moved[2] <= params.cost_threshold:
            break
        threshold /= 2
        again = placed_with(params.replace(cost_threshold=threshold))
        if again.supports.size > 2 and (tried := on_rod(again))[2] < moved[2]:
            note = (f"placed on the chords at the threshold {threshold:.3g} m^2 for the rod "
                    f"to come nearer J_s* (count_on_rod)")
            best, moved = again._replace(warnings=[*again.warnings, note]), tried
    if params.count_search and moved[2] > params.cost_threshold:
        best, moved = _count_searched(shape, step, best, moved, apexes=apexes,
                                      on_rod=moved_supports, d_max=d_max, params=params)
    return best, moved


def _count_searched(shape: np.ndarray, step: float, best: Placement,
                    moved: tuple[np.ndarray, dict, float], *, apexes: list[BendApex],
                    on_rod: OnRod, d_max: float, params: PlanParams
                    ) -> tuple[Placement, tuple[np.ndarray, dict, float]]:
    """``count_search`` (:mod:`core.planning.count_search`) from the placement found so far."""
    placed = Counted(moved[0], moved[1], moved[2], best.supports, "placement")
    found = search_counts(shape, step, apexes, placed=placed, on_rod=on_rod,
                          min_gap_m=params.gripper, max_span_m=d_max * (1.0 + SPAN_SLACK),
                          threshold=params.cost_threshold)
    if found is placed:
        return best, moved
    note = (f"{found.fixtures} fixtures from the {found.source} of that count moved on the rod, "
            f"its J_s {found.rod_cost:.3g} m^2 against {moved[2]:.3g} m^2 (count_search)")
    chord_cost = shape_cost(shape, found.start, step)
    chosen = Placement(found.supports, found.reasons, chord_cost, [chord_cost],
                       chord_cost <= params.cost_threshold, [note])
    return chosen, (found.supports, found.reasons, found.rod_cost)
