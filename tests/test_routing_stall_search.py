"""``stall_search``: a push that stalls in front of the seat is tried again at other heights."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from core.sim.clip import ClipHandle, ClipParams
from core.skills.clip_fixing import clip_fixing_graph
from core.skills.trace import Transition
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams, routing_clip
from core.tasks.routing import fixing
from core.tasks.routing.leveling import LEVEL_STEP_MAX_M

Z_M = 0.024


def _clip() -> ClipHandle:
    """A clip at (0.3, 0.2) opening along -y, its seat's axis along +x."""
    u, z = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = u, np.cross(z, u), z, (0.3, 0.2, Z_M)
    return ClipHandle("F1", ClipParams(), T, (), ("a", "b"))


def _cable(depth_m: float, height_m: float = 0.0) -> np.ndarray:
    """S_t along +x crossing the clip's middle plane ``depth_m`` in front of the lip line."""
    x = np.linspace(0.0, 0.6, 601)
    return np.c_[x, np.full_like(x, 0.2 - depth_m), np.full_like(x, Z_M + height_m)]


def _stall_trigger() -> str:
    """The description of the skill graph's stall edge, as a runner records it."""
    skill = RouteParams().skill.replace(stall_s=1.0)
    (edge,) = [e for e in clip_fixing_graph(skill).edges
               if e.source == "push_in" and e.target == "error" and e.hold_s == 1.0]
    return edge.trigger.description


def _runner(source: str, trigger: str, *, succeeded: bool = False):
    last = Transition(t_s=7.0, source=source, target="success" if succeeded else "error",
                      trigger=trigger, values={})
    return SimpleNamespace(succeeded=succeeded, transitions=[last])


class _Router:
    """What :func:`fixing.stalled_in_front` reads: params, a look and what it saw."""

    def __init__(self, shape: np.ndarray, failure: str | None = None,
                 observed: np.ndarray | None = None) -> None:
        self.params = RouteParams(features=RouteFeatures(stall_search=True))
        self.shape, self.failure, self.looks = shape, failure, 0
        seen = np.ones(len(shape), dtype=bool) if observed is None else observed
        self.perceiver = SimpleNamespace(observed=seen)

    def look(self):
        self.looks += 1
        return self.shape, self.failure


GOAL = SimpleNamespace(clip=_clip(), axis_xy=np.array([1.0, 0.0]))
IN_FRONT = _cable(0.004, -0.003)
SEATED = _cable(-routing_clip().hold_depth_m)


def test_the_search_visits_one_level_step_above_and_below_the_first_height():
    heights = np.cumsum(fixing.STALL_SEARCH_STEPS_M)
    assert heights.tolist() == pytest.approx([LEVEL_STEP_MAX_M, -LEVEL_STEP_MAX_M])


def test_a_stall_with_the_cable_seen_in_front_of_the_mouth_gives_its_height():
    router = _Router(IN_FRONT)
    height = fixing.stalled_in_front(router, GOAL, _runner("push_in", _stall_trigger()))
    assert height == pytest.approx(-0.003)
    assert router.looks == 1


def _unseen_by_the_clip() -> np.ndarray:
    """The camera saw S_t but around the clip (x within 50 mm of 0.3 m): a bridge there."""
    x = IN_FRONT[:, 0]
    return np.abs(x - 0.3) > 0.05


@pytest.mark.parametrize(("shape", "failure", "observed"), [
    (SEATED, None, None),                          # seen seated: the seat look decides
    (IN_FRONT, "no cable in view", None),          # a failed look says nothing
    (IN_FRONT, None, _unseen_by_the_clip()),       # a bridge's crossing is not a measurement
    (_cable(0.06), None, None),                    # crossing far off the mouth: not a jam
])
def test_no_seen_crossing_in_front_leaves_the_error_standing(shape, failure, observed):
    router = _Router(shape, failure, observed)
    assert fixing.stalled_in_front(router, GOAL, _runner("push_in", _stall_trigger())) is None
    assert router.looks == 1


@pytest.mark.parametrize(("source", "trigger", "succeeded"), [
    ("push_in", "t > 15 s", False),            # the skill's time limit, not a stall
    ("establish_contact", "t > 15 s", False),  # no contact: nothing jammed
    ("push_in", "seated", True),
])
def test_other_ends_are_not_searched_and_cost_no_look(source, trigger, succeeded):
    router = _Router(IN_FRONT)
    runner = _runner(source, trigger, succeeded=succeeded)
    assert fixing.stalled_in_front(router, GOAL, runner) is None
    assert router.looks == 0


class _FixRouter(SimpleNamespace):
    """What :func:`fixing.fix_clip` reads around its skill runs."""

    def status(self, text: str) -> None:
        self.statuses.append(text)

    def perceive(self):
        return IN_FRONT

    def event(self, kind: str, detail: str) -> None:
        self.events.append(kind)


def _fix_router(stall_search: bool) -> _FixRouter:
    features = RouteFeatures(stall_search=stall_search)
    cell = SimpleNamespace(fine_near=lambda clips: None)
    return _FixRouter(params=RouteParams(features=features), cell=cell, statuses=[], events=[],
                      motion=SimpleNamespace(node=""), state=SimpleNamespace(roles=None,
                                                                             fixture="F1"),
                      clips=(GOAL.clip,))


UP, DOWN = fixing.STALL_SEARCH_STEPS_M


@pytest.mark.parametrize(("stall_search", "heights", "shifts"), [
    (True, [-0.003] * 5, [None, UP, DOWN]),      # seen low: up, then as far below the start
    (True, [0.002] * 5, [None, -UP, -DOWN]),     # seen high: down first
    (True, [0.0, 0.002, 0.0], [None, UP, DOWN]),  # seen level: up first (sag); the side stays
    (True, [-0.003, None], [None, UP]),          # the second run got in (or was not seen)
    (False, [-0.003] * 5, [None]),               # off: the first Error ends it
])
def test_fix_clip_runs_the_skill_again_per_step_until_a_run_ends_otherwise(
        monkeypatch, stall_search, heights, shifts):
    runs: list[float | None] = []
    monkeypatch.setattr(fixing, "CellPlant", lambda *a, **k: "plant")

    def run_skill(router, goal, task, plant, shape, *, shift_m=None):
        runs.append(shift_m)
        return SimpleNamespace(node="error", height=heights[len(runs) - 1])

    monkeypatch.setattr(fixing, "run_skill", run_skill)
    backs: list[str] = []
    monkeypatch.setattr(fixing, "back_off", lambda router, goal: backs.append(goal.clip.name))
    monkeypatch.setattr(fixing, "stalled_in_front", lambda r, g, runner: runner.height)
    router = _fix_router(stall_search)
    runner = fixing.fix_clip(router, GOAL)
    assert [r is None for r in runs] == [s is None for s in shifts]
    assert [r for r in runs if r is not None] == pytest.approx([s for s in shifts if s is not None])
    assert router.events.count("stall_search") == len(shifts) - 1
    assert len(backs) == len(shifts) - 1  # each run again starts from the backed-off grasps
    assert runner.node == "error"


class _Motion:
    def __init__(self) -> None:
        self.moves: list[dict] = []

    def move_together(self, paths: dict) -> None:
        self.moves.append(paths)


def _pose(x_m: float, y_m: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x_m, y_m, Z_M + 0.001)
    return T


def _back_off(poses: dict[str, np.ndarray]) -> list[dict]:
    arms = {a: SimpleNamespace(T_board_tcp=T) for a, T in poses.items()}
    motion = _Motion()
    router = SimpleNamespace(cell=SimpleNamespace(state=lambda: SimpleNamespace(
        arm=lambda a: arms[a])), motion=motion)
    fixing.back_off(router, GOAL)
    return motion.moves


def test_back_off_brings_grasps_past_the_lip_line_to_where_a_straight_segment_touches_it():
    """Known answer: the clip opens along -y from y = 0.2, so a grasp's depth is 0.2 - y."""
    lip_clear = GOAL.clip.params.lip_clear_m
    poses = {"leader": _pose(0.22, 0.2 + 0.03), "follower": _pose(0.38, 0.2 - 0.01)}
    (paths,) = _back_off(poses)
    # The leader stood 30 mm past the lip line: it moves to lip_clear in front, x and z kept.
    start, end = paths["leader"]
    assert np.allclose(start, poses["leader"])
    assert end[:3, 3] == pytest.approx([0.22, 0.2 - lip_clear, Z_M + 0.001])
    # The follower stood 10 mm in front already: it does not move.
    assert "follower" not in paths


def test_back_off_moves_nothing_when_both_grasps_are_in_front():
    assert _back_off({a: _pose(0.3, 0.19) for a in ("leader", "follower")}) == []
