"""``give_way``: the empty-handed arm moves out of the way of the other's pick up of the head."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from core.errors import PlanningError
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams
from core.tasks.routing import Router, exchange
from core.tasks.routing.arm_planning import GIVE_WAY_HEIGHT_M
from core.tasks.routing.tracking import APPROACH_YAWS_RAD

#: S_t along +x on the board, 5 cm apart; the pick-up candidates are its inner points.
S_T = np.array([[0.1 + 0.05 * i, 0.2, 0.002] for i in range(6)])
CANDIDATES = (4, 3, 2)


def _router(give_way: bool, follower_holds: bool = False) -> SimpleNamespace:
    """The parts of a Router that the pick up's descent and ``give_way`` use."""
    events: list[tuple[str, str]] = []
    moved: list[str] = []
    features = RouteFeatures().switched(("give_way",), give_way)
    return SimpleNamespace(
        params=SimpleNamespace(features=features),
        state=SimpleNamespace(roles=SimpleNamespace(leader="follower", follower="leader"),
                              fixture="F2"),
        motion=SimpleNamespace(grasp_z=lambda z: 0.0105, z_free_m=0.1,
                               holding=lambda arm: follower_holds),
        planner=SimpleNamespace(give_way=lambda arm, yaws: moved.append(arm)),
        z_entry=0.025,
        event=lambda kind, detail: events.append((kind, detail)),
        events=events,
        moved=moved,
    )


@pytest.fixture
def blocked_until_moved(monkeypatch: pytest.MonkeyPatch):
    """``come_down`` fails at the first candidate until the other arm has moved."""
    tried: list[tuple[float, float]] = []

    def come_down(router, role, approach, target, turns) -> None:
        del role, approach, turns
        xy = (round(float(target[0, 3]), 3), round(float(target[1, 3]), 3))
        tried.append(xy)
        if xy == (0.3, 0.2) and not router.moved:
            raise PlanningError("all 8 IK solutions collide (leader/panda_hand)")

    monkeypatch.setattr(exchange, "come_down", come_down)
    monkeypatch.setattr(exchange, "carry_turns", lambda router, goal, target: (0.0, 0.0))
    return tried


def test_with_give_way_the_other_arm_moves_and_the_first_point_is_taken(
        blocked_until_moved: list) -> None:
    router = _router(give_way=True)
    k = exchange.come_down_at_head(router, None, S_T, CANDIDATES)
    assert k == CANDIDATES[0]
    assert router.moved == ["leader"]
    assert blocked_until_moved == [(0.3, 0.2), (0.3, 0.2)]
    assert [kind for kind, _ in router.events] == ["gave_way"]


def test_without_give_way_the_next_point_further_in_is_taken(blocked_until_moved: list) -> None:
    router = _router(give_way=False)
    k = exchange.come_down_at_head(router, None, S_T, CANDIDATES)
    assert k == CANDIDATES[1]
    assert router.moved == []
    assert blocked_until_moved == [(0.3, 0.2), (0.25, 0.2)]
    assert router.events == []


def test_an_arm_that_holds_the_cable_does_not_give_way(blocked_until_moved: list) -> None:
    router = _router(give_way=True, follower_holds=True)
    assert exchange.come_down_at_head(router, None, S_T, CANDIDATES) == CANDIDATES[1]
    assert router.moved == []


def test_the_other_arm_gives_way_once_per_pick_up(monkeypatch: pytest.MonkeyPatch) -> None:
    def never(router, role, approach, target, turns) -> None:
        raise PlanningError("no IK")

    monkeypatch.setattr(exchange, "come_down", never)
    monkeypatch.setattr(exchange, "carry_turns", lambda router, goal, target: (0.0, 0.0))
    router = _router(give_way=True)
    with pytest.raises(PlanningError, match="no pick up of the head at 4 points"):
        exchange.come_down_at_head(router, None, S_T, CANDIDATES)
    assert router.moved == ["leader"]


@pytest.mark.slow
def test_the_give_way_pose_is_behind_the_board_edge_high_up() -> None:
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=1.0),
                           PlanParams(gripper=0.13))
    features = RouteFeatures().with_("give_way")
    router = Router(layout, RouteParams(use_perception=False, features=features), record=False)
    board = router.scene.board
    other = router.state.roles.follower
    assert exchange.give_way(router)  # the empty-handed follower moves, and says so
    assert router.events[-1].kind == "gave_way"
    router.planner.give_way(router.state.roles.leader, APPROACH_YAWS_RAD)
    for arm in (other, router.state.roles.leader):
        tcp = router.cell.state().arm(arm).tcp_position
        assert tcp[2] == pytest.approx(GIVE_WAY_HEIGHT_M, abs=0.01)
        assert not 0.0 <= tcp[1] <= board.width  # behind the board's edge on its own side
