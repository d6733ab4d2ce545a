"""The guarded carry: a move pressed against an obstacle stops on the estimated force."""

from __future__ import annotations

import numpy as np
import pytest
from route_layouts import one_fixture_layout  # tests/ is on sys.path

from core.tasks.route_params import CARRY_GUARD_N, RouteParams
from core.tasks.routing import Router
from core.tasks.routing.motion import MoveBlocked
from core.tasks.trajectory import PoseTrajectory, SpeedLimits


@pytest.mark.slow
def test_a_carry_into_the_board_stops_on_the_estimated_force_and_holds() -> None:
    params = RouteParams(use_perception=False, speed=SpeedLimits(0.25, 0.8))
    router = Router(one_fixture_layout(), params, record=False)
    router.grasp_head()
    arm = router.roles.leader
    motion = router.motion
    T = router.cell.state().arm(arm).T_board_tcp
    below = T.copy()
    below[2, 3] -= 0.08  # 8 cm into the board: the spring would press with tens of newtons
    start_s = router.cell.time_s
    with pytest.raises(MoveBlocked, match="estimated external force"):
        motion.move({arm: PoseTrajectory(np.array([T, below]), params.speed)},
                    guard_N=CARRY_GUARD_N)
    state = router.cell.state().arm(arm)
    # Stopped before the path's end, the target back at the TCP: the arm presses no more.
    assert router.cell.time_s - start_s < PoseTrajectory(np.array([T, below]),
                                                         params.speed).duration_s
    np.testing.assert_allclose(state.T_board_target[:3, 3], state.tcp_position, atol=0.01)
    assert np.linalg.norm(state.wrench_estimate[:3]) < CARRY_GUARD_N
    assert state.tcp_position[2] > below[2, 3] + 0.05
