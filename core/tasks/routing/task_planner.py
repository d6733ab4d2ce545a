"""The task planner's skill selection (paper, "Skill-based planning").

The planner selects the skill from the DLO status at the current fixture: shape tracking until
both robots are at their poses near psi_i (the leader's x_h at ``x'_1``, the follower at its
grasp on S_t), then the follower grasps, then clip fixing (which itself runs on T and C), then
the follower releases; this repeats for every fixture.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Skill = Literal["shape_tracking", "grasp", "clip_fixing", "release", "done"]


@dataclass(frozen=True)
class FixtureStatus:
    """What the planner knows at the current fixture.

    Attributes:
        head_at_pose: x_h is at the leader's pose near psi_i.
        follower_at_pose: The follower is at its grasp pose on S_t.
        follower_holding: The follower's gripper holds the cable.
        fixed: The clip-fixing skill ended in Success at this fixture.
    """

    head_at_pose: bool = False
    follower_at_pose: bool = False
    follower_holding: bool = False
    fixed: bool = False


def select_skill(head_at_pose: bool, follower_at_pose: bool, follower_holding: bool,
                 fixed: bool) -> Skill:
    """The skill the status calls for at the current fixture (module docstring)."""
    if fixed:
        return "release" if follower_holding else "done"
    if follower_holding:
        return "clip_fixing"
    if head_at_pose and follower_at_pose:
        return "grasp"
    return "shape_tracking"


def next_skill(status: FixtureStatus) -> Skill:
    """:func:`select_skill` of a :class:`FixtureStatus`."""
    return select_skill(status.head_at_pose, status.follower_at_pose, status.follower_holding,
                        status.fixed)


class GraspMissed(Exception):
    """Internal: the fingers closed on nothing (the router retries the fixture)."""


class ClipFailed(Exception):
    """Internal: the clip-fixing skill ended in Error (the router retries the fixture)."""


class SeenOutOfSeat(Exception):
    """Internal: a fixture believed clipped behind the current one was seen out of its seat.

    Seen: on the perceived S_t (:func:`core.tasks.routing.maintenance.check_behind`), not the
    simulator's clip state, which only scores the run.

    Attributes:
        index: The fixture's index along the route (the router routes it again).
    """

    def __init__(self, index: int) -> None:
        super().__init__(f"fixture {index} was seen out of its seat")
        self.index = index
