"""Push in's switches: ``snug_push`` (the seat margin) and ``firm_push`` (the push force)."""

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
from core.tasks.routing.fixing import firm_push_N, skill_params


def _skill(snug_push: bool, clip: ClipParams, firm_push: bool = False, **params):
    features = RouteFeatures().switched(("snug_push",), snug_push)
    features = features.switched(("firm_push",), firm_push)
    router = SimpleNamespace(params=RouteParams(features=features, **params))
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


def test_firm_push_leaves_the_passage_share_at_the_seat_margin_on_the_stiffness_ceiling():
    """Known answer: f_p - k_max * margin is half the clip's passage force."""
    params, clip = RouteParams(), routing_clip()
    k_max = float(params.cell.adaptive.k_max[0])
    margin = params.skill.seat_margin_m
    f_p = firm_push_N(params, clip, margin)
    assert f_p - k_max * margin == pytest.approx(clip.snap_force_N / 2)
    # The routing cell: 3000 N/m ceiling, 3.5 mm margin, 11.76 N passage: about 16.4 N.
    assert f_p == pytest.approx(clip.snap_force_N / 2 + 3000.0 * 0.0035)
    assert _skill(False, clip, firm_push=True).f_p_N == pytest.approx(f_p)


def test_firm_push_takes_the_snug_margin_and_is_never_softer_than_the_configured_push():
    clip = routing_clip()
    both = _skill(True, clip, firm_push=True)
    k_max = float(RouteParams().cell.adaptive.k_max[0])
    assert both.f_p_N == pytest.approx(clip.snap_force_N / 2 + k_max * both.seat_margin_m)
    # With the fixed stiffness (1000 N/m) the sized push is below the configured 10 N.
    fixed = _skill(False, clip, firm_push=True, adaptive_stiffness=False)
    assert firm_push_N(RouteParams(adaptive_stiffness=False), clip, 0.0035) < 10.0
    assert fixed.f_p_N == pytest.approx(RouteParams().skill.f_p_N)
    assert _skill(False, clip).f_p_N == pytest.approx(RouteParams().skill.f_p_N)
