"""The seen seat during contact establishment, and the seat test on the seen vertices only."""

from types import SimpleNamespace

import numpy as np
import pytest
from clip_task import EXACT, TASK, U, X

from core.errors import ParameterError
from core.skills import Measurement, start_clip_fixing
from core.skills.triggers import ShapeInSeat
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams, routing_clip
from core.tasks.routing.fixing import skill_params

DT = 1e-3
SEEN = ShapeInSeat(behind_m=0.002, depth_m=0.02, half_height_m=0.005)
HEAD_DEPTH_M = -0.005  # the leader 5 mm in front of the entry: still approaching


def cable_across(depth_m: float) -> np.ndarray:
    """S_t straight along x' through the clip, ``depth_m`` behind the entry along -u (21,)."""
    along = np.linspace(-0.1, 0.1, 21)[:, None]
    return TASK.entry_world + along * X - depth_m * U


def establishing(params):
    """A runner in contact establishment, and its tick counter."""
    runner = start_clip_fixing(TASK, params)
    for k, tension in enumerate((0.0, 3.0)):
        runner.step(Measurement(k * DT, TASK.entry_world + 0.1 * X + 0.01 * U, -tension * X))
    assert runner.node == "establish_contact"
    return runner, 2


def tick(runner, k, shape, observed=None):
    """One tick taut, out of contact (f_u 1 N < F_c), the leader still in front."""
    runner.step(Measurement(k * DT, TASK.entry_world + 0.1 * X + HEAD_DEPTH_M * -U,
                            -3.0 * X + 1.0 * U, shape_world=shape, shape_observed=observed))
    return runner.node


def test_a_seen_seat_ends_contact_establishment_only_with_the_switch():
    seated = cable_across(0.008)
    on, k = establishing(EXACT.replace(seen_seat=SEEN, seen_seat_in_contact=True))
    assert tick(on, k, seated) == "success"
    last = on.transitions[-1]
    assert (last.source, last.target) == ("establish_contact", "success")
    assert last.values["seat_depth_m"] == pytest.approx(0.008)
    # The paper's graph and push in's seen seat alone keep establishing contact.
    for params in (EXACT, EXACT.replace(seen_seat=SEEN)):
        off, k = establishing(params)
        assert tick(off, k, seated) == "establish_contact"


def test_the_seat_test_counts_only_crossings_between_seen_vertices():
    seated = cable_across(0.008)  # crosses the middle plane between vertices 9 and 10 (of 21)
    params = EXACT.replace(seen_seat=SEEN, seen_seat_in_contact=True)
    seen_all, seen_but_the_clip = np.ones(21, bool), np.ones(21, bool)
    seen_but_the_clip[10] = False  # a bridge across the arms there: drawn, not measured
    runner, k = establishing(params)
    assert tick(runner, k, seated, seen_but_the_clip) == "establish_contact"
    runner, k = establishing(params)
    assert tick(runner, k, seated, seen_all) == "success"


def test_an_observed_mask_must_match_the_shape():
    with pytest.raises(ParameterError, match="one flag per vertex"):
        Measurement(0.0, TASK.entry_world, np.zeros(3), shape_world=cable_across(0.008),
                    shape_observed=np.ones(20, bool))
    with pytest.raises(ParameterError, match="one flag per vertex"):
        Measurement(0.0, TASK.entry_world, np.zeros(3), shape_observed=np.ones(3, bool))
    with pytest.raises(ParameterError, match="seen_seat"):
        EXACT.replace(seen_seat_in_contact=True)


@pytest.mark.parametrize(("early_seat", "seat_look"), [(True, True), (False, True),
                                                        (True, False)])
def test_early_seat_sets_the_skill_s_edge_with_the_seat_look(early_seat, seat_look):
    features = RouteFeatures(early_seat=early_seat, seat_look=seat_look)
    router = SimpleNamespace(params=RouteParams(features=features))
    skill = skill_params(router, SimpleNamespace(params=routing_clip()))
    assert skill.seen_seat_in_contact == (early_seat and seat_look)
    assert (skill.seen_seat is not None) == seat_look
