"""Arm roles and their non-crossing assignment to the two grasps at a fixture."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.errors import ParameterError
from core.skills.roles import ArmRoles
from core.tasks.role_assignment import choose_roles

# The routing cell's bases: the two long sides of the 0.7 m x 0.4 m board, 0.96 m apart.
BASES = {"leader": np.array([0.35, -0.28]), "follower": np.array([0.35, 0.68])}


def test_roles_default_swap_and_lookup():
    roles = ArmRoles()
    assert (roles.leader, roles.follower) == ("leader", "follower")
    assert not roles.is_swapped
    swapped = roles.swapped
    assert (swapped.leader, swapped.follower) == ("follower", "leader")
    assert swapped.is_swapped
    assert swapped.arm("leader") == "follower"
    assert swapped.swapped == roles


@pytest.mark.parametrize("leader, follower", [("leader", "leader"), ("left", "follower")])
def test_roles_must_name_each_arm_once(leader, follower):
    with pytest.raises(ParameterError, match="each arm once"):
        ArmRoles(leader, follower)


def test_roles_unknown_role():
    with pytest.raises(ParameterError, match="unknown role"):
        ArmRoles().arm("helper")


def test_demo_second_fixture_swaps_roles():
    # The demo's F2 sits next to the follower's base: the leader would reach across the board
    # past the follower's hand. Reaches by hand: |(0.35,-0.28)-(0.40,0.37)| = 0.6519,
    # |(0.35,0.68)-(0.26,0.25)| = 0.4393; swapped 0.3140 + 0.5376.
    choice = choose_roles(BASES, np.array([0.40, 0.37]), np.array([0.26, 0.25]), ArmRoles())
    assert choice.handover
    assert choice.roles == ArmRoles().swapped
    assert choice.reach_m == pytest.approx(0.3140 + 0.5376, abs=2e-4)
    assert choice.other_reach_m == pytest.approx(0.6519 + 0.4393, abs=2e-4)


def test_small_saving_keeps_the_roles():
    # Grasps level across the board's middle: both assignments reach alike.
    head, tail = np.array([0.45, 0.21]), np.array([0.25, 0.19])
    choice = choose_roles(BASES, head, tail, ArmRoles(), min_gain_m=0.05)
    assert not choice.handover
    assert choice.roles == ArmRoles()
    assert abs(choice.reach_m - choice.other_reach_m) < 0.05


def test_bad_inputs():
    with pytest.raises(ParameterError, match="missing"):
        choose_roles({"leader": BASES["leader"]}, np.zeros(2), np.ones(2), ArmRoles())
    with pytest.raises(ParameterError, match="head_side_xy"):
        choose_roles(BASES, np.array([np.nan, 0.0]), np.ones(2), ArmRoles())
    with pytest.raises(ParameterError, match="min_gain_m"):
        choose_roles(BASES, np.zeros(2), np.ones(2), ArmRoles(), min_gain_m=-1.0)


def _cross(a, b, c, d) -> bool:
    """Segments ab and cd properly intersect."""
    def orient(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    return (orient(a, b, c) * orient(a, b, d) < 0) and (orient(c, d, a) * orient(c, d, b) < 0)


board_point = st.tuples(st.floats(0.0, 0.7), st.floats(0.0, 0.4))


@settings(max_examples=300, deadline=None)
@given(head=board_point, tail=board_point, swapped=st.booleans())
def test_shortest_assignment_never_crosses(head, tail, swapped):
    head, tail = np.array(head), np.array(tail)
    current = ArmRoles().swapped if swapped else ArmRoles()
    choice = choose_roles(BASES, head, tail, current, min_gain_m=0.0)
    assert choice.reach_m <= choice.other_reach_m + 1e-12
    roles = choice.roles
    assert not _cross(BASES[roles.leader], head, BASES[roles.follower], tail)
    assert choice.handover == (roles != current)
