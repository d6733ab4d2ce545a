"""``snug_push``: push in's seat check demands the travel from first contact to the snug seat."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from core.sim.clip import ClipParams
from core.skills.clip_fixing import clip_fixing_graph
from core.skills.triggers import AllOf, PastMark
from core.tasks.route_features import RouteFeatures
from core.tasks.route_params import RouteParams, routing_clip
from core.tasks.routing.fixing import skill_params


def _skill(snug_push: bool, clip: ClipParams):
    features = RouteFeatures().switched(("snug_push",), snug_push)
    router = SimpleNamespace(params=RouteParams(features=features))
    return skill_params(router, SimpleNamespace(params=clip))


def test_a_centred_cable_touches_the_resting_lips_lip_clear_in_front_of_the_lip_line():
    """Known answer: the cable's axis and the lip's centre lie a radius sum apart."""
    p = ClipParams()
    reach = p.cable_radius_m + p.lip_radius_m
    lip_centre = np.array([0.0, p.entry_gap_m / 2 + p.lip_radius_m])
    axis = np.array([p.lip_clear_m, 0.0])
    assert np.linalg.norm(axis - lip_centre) == pytest.approx(reach)
    # 2 cm clip, 4 mm cable, 3 mm gap, 1.5 mm lips: sqrt(3.5^2 - 3^2) mm.
    assert p.lip_clear_m == pytest.approx(math.sqrt(3.5**2 - 3.0**2) * 1e-3)


@pytest.mark.parametrize("clip", [routing_clip(), ClipParams(cable_diameter_m=0.006,
                                                             entry_gap_m=0.004, depth_m=0.025)])
def test_snug_push_adds_the_lip_passage_to_the_seat_margin(clip):
    on, off = _skill(True, clip), _skill(False, clip)
    assert off.seat_margin_m == pytest.approx(RouteParams().skill.seat_margin_m)
    assert on.seat_margin_m == pytest.approx(clip.lip_clear_m + clip.snug_depth_m)
    assert on.seat_margin_m > off.seat_margin_m
    # Only the margin changes: the seat look and the stall exit stay as the other switches set.
    assert on.replace(seat_margin_m=off.seat_margin_m) == off


def test_the_seat_check_of_the_skill_graph_uses_the_snug_margin():
    skill = _skill(True, routing_clip())
    seated = [e.trigger for e in clip_fixing_graph(skill).edges
              if e.source == "push_in" and e.target == "success"
              and isinstance(e.trigger, AllOf)]
    marks = [t for t in seated[0].parts if isinstance(t, PastMark)]
    assert marks[0].margin_m == pytest.approx(routing_clip().lip_clear_m
                                              + routing_clip().snug_depth_m)
