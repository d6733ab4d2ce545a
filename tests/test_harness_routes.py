"""The routing suite's rows: seed ranges and the failure class of a run."""

from __future__ import annotations

import pytest

from core.errors import ParameterError
from core.experiments.harness_routes import (
    MARKDOWN_HEADER,
    failure_class,
    failure_site,
    format_row,
    markdown_row,
    parse_seeds,
)
from core.tasks.events import RouteEvent
from core.tasks.routing import RouteResult
from core.tasks.shape_error import ShapeErrorResult


def _result(clipped: tuple[bool, ...], mean_m: float, events: list[RouteEvent]) -> RouteResult:
    return RouteResult(fixtures=len(clipped), clipped=clipped, success=all(clipped),
                       shape_error=ShapeErrorResult(mean_m, 2 * mean_m), sim_time_s=1.0,
                       wall_time_s=1.0, events=tuple(events))


def _event(kind: str, fixture: str | None, detail: str = "") -> RouteEvent:
    return RouteEvent(0.0, kind, fixture, 1, detail)


def test_seed_ranges() -> None:
    assert parse_seeds("1000-1003") == (1000, 1001, 1002, 1003)
    assert parse_seeds("7") == (7,)
    for bad in ("3-1", "a-b", "-2", "1-"):
        with pytest.raises(ParameterError):
            parse_seeds(bad)


@pytest.mark.parametrize(("clipped", "mean_m", "events", "expected"), [
    ((True, True), 0.004, [], ""),
    ((True, True), 0.013, [], "shape error"),
    ((True, False), 0.004, [_event("grasp_missed", "F2")], "missed grasp"),
    ((True, False), 0.004, [_event("grasp_missed", "F2"), _event("clip_error", "F2")],
     "clip error"),
    ((False,), 0.004, [_event("planning_failed", "F1", "the leader cannot reach the TCP pose")],
     "unreachable"),
    ((False,), 0.004, [_event("planning_failed", "F1", "no joint path to any of 3 IK goals")],
     "planning failure"),
    ((False, True), 0.004, [_event("clipped", "F1")], "clip error"),
    ((True,), 0.004, [_event("simulation_diverged", "F1")], "diverged"),
])
def test_failure_class(clipped, mean_m, events, expected) -> None:
    assert failure_class(_result(clipped, mean_m, events)) == expected


def test_a_row_names_its_failure() -> None:
    row = {"shape": "seed3", "fixtures": 2, "clipped": 2, "shape_error_mean": 0.0129,
           "shape_error_max": 0.0368, "sim_time": 69.5, "wall_time": 947.3,
           "failure": "shape error"}
    assert format_row(row).split()[-2:] == ["shape", "error"]
    assert format_row({**row, "failure": ""}).endswith("ok")


@pytest.mark.parametrize(("clipped", "mean_m", "events", "expected"), [
    ((True, True), 0.004, [], (None, "")),
    ((True, True), 0.013, [], (None, "mean shape error 13.0 mm > 10 mm")),
    ((True, False), 0.004,
     [_event("grasp_missed", "F2", "closed on nothing"), _event("clip_error", "F2", "timed out")],
     ("F2", "timed out")),
    ((False, True), 0.004, [_event("clipped", "F1")],
     ("F1", "believed clipped, not seated at the end")),
    ((True,), 0.004, [_event("simulation_diverged", "F1", "NaN in the state")],
     ("F1", "NaN in the state")),
])
def test_failure_site_names_the_fixture_and_the_reason(clipped, mean_m, events, expected) -> None:
    assert failure_site(_result(clipped, mean_m, events)) == expected


def test_the_table_shows_where_a_run_failed() -> None:
    row = {"shape": "seed2", "fixtures": 4, "clipped": 2, "shape_error_mean": 0.0177,
           "shape_error_max": 0.049, "sim_time": 281.2, "wall_time": 1789.6,
           "failed_fixture": "F3", "failure": "clip error"}
    assert format_row(row).split()[-3:] == ["F3", "clip", "error"]
    assert format_row({**row, "failed_fixture": None}).split()[-3:] == ["-", "clip", "error"]


def test_the_results_document_row_shows_every_column() -> None:
    row = {"shape": "seed2", "fixtures": 4, "clipped": 2, "success": False,
           "shape_error_mean": 0.0177, "shape_error_max": 0.0494, "sim_time": 281.2,
           "wall_time": 1789.6, "failed_fixture": "F3", "failure": "clip error",
           "perception": {"looks": 64, "failures": 5, "oracle_reads": 0}}
    cells = [c.strip() for c in markdown_row(row, 0.7512).strip("|").split("|")]
    assert cells == ["seed2", "0.75", "4", "2/4", "17.7 / 49.4", "281.2 / 1790", "64 / 5 / 0",
                     "clip error at F3"]
    ok = {**row, "clipped": 4, "success": True, "failure": "", "failed_fixture": None}
    assert markdown_row(ok).strip("|").split("|")[-1].strip() == "ok"
    crashed = {"shape": "seed7", "success": False, "failure": "planning failure", "error": "x"}
    assert markdown_row(crashed).count("|") == MARKDOWN_HEADER.splitlines()[0].count("|")
