"""The guarded carry: a move pressed against an obstacle stops on the estimated force."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from route_layouts import one_fixture_layout  # tests/ is on sys.path

from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import CARRY_GUARD_N, JAM_GUARD_N, RouteParams
from core.tasks.routing import Router, fixture_loop, tracking
from core.tasks.routing.motion import MoveBlocked
from core.tasks.trajectory import PoseTrajectory, SpeedLimits


@pytest.fixture(scope="module")
def holding() -> Router:
    """A router with ``carry_guard`` on whose leader holds the head past the assistive fixture."""
    params = RouteParams(use_perception=False, speed=SpeedLimits(0.25, 0.8),
                         features=RouteFeatures().with_("carry_guard"))
    router = Router(one_fixture_layout(), params, record=False)
    router.grasp_head()
    return router


@pytest.mark.slow
def test_a_carry_into_the_board_stops_on_the_estimated_force_and_holds(holding: Router) -> None:
    router, motion = holding, holding.motion
    arm = router.roles.leader
    T = router.cell.state().arm(arm).T_board_tcp
    below = T.copy()
    below[2, 3] -= 0.08  # 8 cm into the board: the spring would press with tens of newtons
    path = PoseTrajectory(np.array([T, below]), router.params.speed)
    start_s = router.cell.time_s
    with pytest.raises(MoveBlocked, match="estimated external force"):
        motion.move({arm: path}, guard_N=CARRY_GUARD_N)
    state = router.cell.state().arm(arm)
    # Stopped before the path's end, the target back at the TCP: the arm presses no more.
    assert router.cell.time_s - start_s < path.duration_s
    assert state.tcp_position[2] > below[2, 3] + 0.05
    np.testing.assert_allclose(state.T_board_target[:3, 3], state.tcp_position, atol=0.01)
    assert np.linalg.norm(state.wrench_estimate[:3]) < CARRY_GUARD_N


@pytest.mark.slow
def test_a_blocked_lay_of_the_end_lets_the_head_go_where_it_is(holding: Router,
                                                               monkeypatch) -> None:
    router = holding
    leader = router.state.roles.leader
    assert router.motion.holding(leader)

    def blocked(trajectories, postures=None, *, guard_N=None):
        assert guard_N == CARRY_GUARD_N
        raise MoveBlocked("the move was blocked: an arm's estimated external force ...")

    monkeypatch.setattr(router.motion, "move", blocked)
    monkeypatch.setattr(router.motion, "lift", lambda arm, dz, to_height=None: None)
    fixture_loop.finish(router)
    kinds = [(e.kind, e.detail) for e in router.events[-2:]]
    assert kinds[0][0] == "planning_failed" and "laying the end" in kinds[0][1]
    assert kinds[1][0] == "released"
    assert not router.motion.holding(leader)


def test_the_carry_guard_switch_sets_the_guard() -> None:
    on = SimpleNamespace(params=SimpleNamespace(features=RouteFeatures().with_("carry_guard")))
    off = SimpleNamespace(params=SimpleNamespace(features=RouteFeatures()))  # off by default
    assert tracking.carry_guard_N(on) == CARRY_GUARD_N
    assert tracking.carry_guard_N(off) is None


def test_the_jam_guard_is_the_higher_guard_and_the_lower_wins() -> None:
    def router(features: RouteFeatures) -> SimpleNamespace:
        return SimpleNamespace(params=SimpleNamespace(features=features))

    assert tracking.carry_guard_N(router(RouteFeatures().with_("jam_guard"))) == JAM_GUARD_N
    both = router(RouteFeatures().with_("jam_guard", "carry_guard"))
    assert tracking.carry_guard_N(both) == CARRY_GUARD_N < JAM_GUARD_N
