"""Routing generated harness paths: one row per shape, with its failure class.

A run succeeds when every planned fixture is clipped (the simulator's seat test) and the mean
shape error is at most ``SHAPE_ERROR_LIMIT_M`` (this project's own target; the paper reports no
such number). A failed run gets one class, from the events of its first fixture left empty:
``unreachable`` (the layout or a pose out of an arm's reach), ``missed grasp``, ``clip error``
(the skill's Error, or a cable that left a clip it was believed in), ``planning failure``,
``diverged`` (the simulation), or ``shape error`` (all clipped, the mean over the limit).
"""

from __future__ import annotations

import re
import time

import numpy as np

from core.commands.route import ROUTE_GRIPPER_M, route_plan_params
from core.errors import ClipwrightError, ParameterError, SceneError
from core.experiments.harness_paths import harness_path
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.tasks.route_params import RouteParams
from core.tasks.routing import RouteResult, route

#: Largest mean shape error of a successful run, in [m] (this project's target).
SHAPE_ERROR_LIMIT_M = 0.010
_FAILURE_KINDS = {"grasp_missed": "missed grasp", "clip_error": "clip error",
                  "planning_failed": "planning failure"}


def parse_seeds(text: str) -> tuple[int, ...]:
    """The seeds of ``A-B`` (inclusive) or ``A``.

    Raises:
        ParameterError: Not of that form, or B < A.
    """
    match = re.fullmatch(r"(\d+)(?:-(\d+))?", text.strip())
    if match is None:
        raise ParameterError(f"--seeds must be A-B or A with integers A <= B, got {text!r}")
    first = int(match.group(1))
    last = int(match.group(2) or first)
    if last < first:
        raise ParameterError(f"--seeds {text!r}: the last seed is below the first")
    return tuple(range(first, last + 1))


def failure_class(result: RouteResult) -> str:
    """The class of a run's failure (module docstring); "" for a success."""
    events = result.events
    if any(e.kind == "simulation_diverged" for e in events):
        return "diverged"
    empty, mine = _first_empty(result)
    if empty is None:
        return "" if result.shape_error.mean_m <= SHAPE_ERROR_LIMIT_M else "shape error"
    if any(e.kind == "clipped" for e in mine):
        return "clip error"  # believed clipped, out of the clip at the end
    failures = [e for e in mine if e.kind in _FAILURE_KINDS]
    if not failures:
        return "planning failure"
    last = failures[-1]
    if last.kind == "planning_failed" and "reach" in last.detail:
        return "unreachable"
    return _FAILURE_KINDS[last.kind]


def failure_site(result: RouteResult) -> tuple[str | None, str]:
    """Where and why a run failed: the first fixture left empty and its last failure's detail.

    (None, "") for a success; (None, the error) for a shape error, which belongs to no one
    fixture; a divergence's own fixture and detail.
    """
    diverged = [e for e in result.events if e.kind == "simulation_diverged"]
    if diverged:
        return diverged[-1].fixture, diverged[-1].detail
    empty, mine = _first_empty(result)
    if empty is None:
        mean_mm = result.shape_error.mean_m * 1e3
        if result.shape_error.mean_m <= SHAPE_ERROR_LIMIT_M:
            return None, ""
        return None, f"mean shape error {mean_mm:.1f} mm > {SHAPE_ERROR_LIMIT_M * 1e3:g} mm"
    if any(e.kind == "clipped" for e in mine):
        return empty, "believed clipped, not seated at the end"
    failures = [e for e in mine if e.kind in _FAILURE_KINDS]
    return empty, failures[-1].detail if failures else "no attempt recorded"


def _first_empty(result: RouteResult) -> tuple[str | None, list]:
    """The first planned fixture left empty (None if all are clipped) and its events."""
    ids = [f"F{k + 1}" for k in range(result.fixtures)]
    empty = [fid for fid, seated in zip(ids, result.clipped, strict=True) if not seated]
    if not empty:
        return None, []
    return empty[0], [e for e in result.events if e.fixture == empty[0]]


def route_points(name: str, points: np.ndarray, params: RouteParams) -> dict:
    """Plan ``points`` (N, 2) [m] as the route command does, route it; the table's row."""
    t0 = time.perf_counter()
    try:
        plan_params = route_plan_params(PlanParams(gripper=ROUTE_GRIPPER_M), params.features)
        layout = plan_fixtures(points, plan_params)
        result = route(layout, params, record=False)
    except SceneError as exc:
        return {"shape": name, "success": False, "failure": "unreachable", "error": str(exc),
                "wall_time": time.perf_counter() - t0}
    except ClipwrightError as exc:
        return {"shape": name, "success": False, "failure": "planning failure",
                "error": str(exc), "wall_time": time.perf_counter() - t0}
    failure = failure_class(result)
    at, detail = failure_site(result)
    return {
        "shape": name, "fixtures": result.fixtures, "clipped": sum(result.clipped),
        "success": failure == "", "failure": failure,
        "failed_fixture": at, "failure_detail": detail,
        "shape_error_mean": result.shape_error.mean_m,
        "shape_error_max": result.shape_error.max_m, "sim_time": result.sim_time_s,
        "wall_time": result.wall_time_s, "perception": result.perception.to_dict(),
        # The whole event log: a failure is diagnosed from the row alone, without a re-run.
        "events": [e.to_dict() for e in result.events],
    }


def route_seed(seed: int, params: RouteParams) -> dict:
    """:func:`route_points` on the generated harness path of ``seed``."""
    return route_points(f"seed{seed}", harness_path(seed), params)


def format_row(row: dict) -> str:
    """One line of the suite's table."""
    if "fixtures" not in row:
        return f"{row['shape']:<12} {row['failure']}: {row.get('error', '')}"
    return (f"{row['shape']:<12} {row['fixtures']:>4} {row['clipped']:>5} "
            f"{row['shape_error_mean'] * 1e3:>8.1f} {row['shape_error_max'] * 1e3:>7.1f} "
            f"{row['sim_time']:>6.1f} {row['wall_time']:>7.1f} "
            f"{row.get('failed_fixture') or '-':>4}  {row['failure'] or 'ok'}")


MARKDOWN_HEADER = (
    "| shape | length m | fixtures | clipped (truth) | mean / max shape error mm | sim / wall s "
    "| looks / failed / oracle reads | result |\n"
    "| --- | ---: | ---: | ---: | --- | --- | --- | --- |"
)


def markdown_row(row: dict, length_m: float | None = None) -> str:
    """One row of the results document's table (``length_m``: the path's length, if known)."""
    length = "-" if length_m is None else f"{length_m:.2f}"
    if "fixtures" not in row:
        return (f"| {row['shape']} | {length} | - | - | - | - | - | "
                f"{row.get('failure') or 'error'}: {row.get('error', '')} |")
    p = row.get("perception") or {}
    looks = f"{p.get('looks', '-')} / {p.get('failures', '-')} / {p.get('oracle_reads', '-')}"
    result = "ok" if row["success"] else row["failure"]
    if row.get("failed_fixture") and not row["success"]:
        result = f"{result} at {row['failed_fixture']}"
    return (f"| {row['shape']} | {length} | {row['fixtures']} | {row['clipped']}/{row['fixtures']} "
            f"| {row['shape_error_mean'] * 1e3:.1f} / {row['shape_error_max'] * 1e3:.1f} "
            f"| {row['sim_time']:.1f} / {row['wall_time']:.0f} | {looks} | {result} |")


TABLE_HEADER = (f"{'shape':<12} {'fix':>4} {'clip':>5} {'mean mm':>8} {'max mm':>7} "
                f"{'sim s':>6} {'wall s':>7} {'at':>4}  failure")
