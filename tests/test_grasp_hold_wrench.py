"""EqualityGrasp.hold_wrench: the per-tick fast form equals the equality force at the flange."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape
from core.tasks.route_params import RouteParams
from core.tasks.routing import Router


def _reference(grasp, model, data, arm: str) -> np.ndarray:
    """The wrench from every constraint row of the equality (the form before the fast path)."""
    eq = grasp._eq[arm]
    rows = np.flatnonzero((data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                          & (data.efc_id == eq))
    if rows.size != 3:
        return np.zeros(6)
    f = data.efc_force[rows].copy()
    hand = grasp._hand[arm]
    anchor = data.xpos[hand] + data.xmat[hand].reshape(3, 3) @ model.eq_data[eq, :3]
    lever = anchor - data.xpos[grasp._flange[arm]]
    return np.r_[f, np.cross(lever, f)]


def _attach(grasp, cell, arm: str, vertex: int) -> None:
    """Activate ``arm``'s equality on a cable vertex where it lies now, as a grasp does."""
    model, data = cell.model, cell.data
    eq, hand = grasp._eq[arm], grasp._hand[arm]
    body = int(grasp._vertex_bodies[vertex])
    model.eq_obj2id[eq] = body
    model.eq_data[eq, :3] = data.xmat[hand].reshape(3, 3).T @ (data.xpos[body] - data.xpos[hand])
    model.eq_data[eq, 3:6] = 0.0
    data.eq_active[eq] = 1


@pytest.fixture(scope="module")
def router() -> Router:
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=1.0),
                           PlanParams(gripper=0.13))
    return Router(layout, RouteParams(use_perception=False), record=False)


@pytest.mark.slow
def test_hold_wrench_is_zero_for_an_arm_that_holds_nothing(router: Router) -> None:
    cell, grasp = router.cell, router.grasp
    cell.step()
    for arm in ("leader", "follower"):
        assert not grasp.holding(cell, arm)
        np.testing.assert_array_equal(grasp.hold_wrench(cell.model, cell.data, arm), np.zeros(6))


@pytest.mark.slow
def test_hold_wrench_equals_the_equality_rows_force_at_the_flange(router: Router) -> None:
    cell, grasp = router.cell, router.grasp
    # The follower's equality too, so that the rows of two equalities must be told apart.
    _attach(grasp, cell, "leader", 5)
    _attach(grasp, cell, "follower", len(grasp._vertex_bodies) - 5)
    seen = 0
    for _ in range(30):
        cell.step()
        for arm in ("leader", "follower"):
            fast = grasp.hold_wrench(cell.model, cell.data, arm)
            np.testing.assert_allclose(fast, _reference(grasp, cell.model, cell.data, arm),
                                       rtol=0, atol=1e-12)
            seen += bool(np.any(fast != 0.0))
    # The anchors sit off the TCP, so the cable's pull holds the equalities with a force.
    assert seen == 60
    grasp.open(cell, "follower")
    cell.step()
    np.testing.assert_array_equal(grasp.hold_wrench(cell.model, cell.data, "follower"),
                                  np.zeros(6))
    assert np.any(grasp.hold_wrench(cell.model, cell.data, "leader") != 0.0)
