"""What a primitive and a trigger see at one tick: plain values, no references to the runner."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from core.skills.status import DloStatus
from core.skills.task import ClipTask


@dataclass(frozen=True)
class TickContext:
    """The skill's view of one control tick.

    Attributes:
        t_s: Time since the skill started, in [s].
        t_node_s: Time since the current node was entered, in [s].
        dt_s: Period since the previous tick, in [s] (0 at the first tick).
        x_leader_world: Leader grasp point in world, in [m].  # (3,)
        f_ext_N: External force on the leader, in [N].  # (3,)
        tension_N: Tension read by the leader, -f_ext . x', in [N].
        f_u_N: Projection f_ext . u on the clip opening, in [N] (> 0 while the clip resists).
        depth_m: Leader position along -u relative to the clip entry, in [m].
        travel_m: Commanded target travel along -u since the current node was entered, in [m].
        depth_rate_m_s: Measured rate of ``depth_m``: the leader's speed along -u since the
            previous tick, in [m/s] (0 at the first tick).
        status: The DLO status (S_t, x_h, T, C) of this tick.
        marks: Positions remembered by earlier transitions (e.g. ``x_c``), in world [m].
        task: The clip and skill frame.
    """

    t_s: float
    t_node_s: float
    dt_s: float
    x_leader_world: np.ndarray
    f_ext_N: np.ndarray
    tension_N: float
    f_u_N: float
    depth_m: float
    travel_m: float
    depth_rate_m_s: float
    status: DloStatus
    marks: Mapping[str, np.ndarray]
    task: ClipTask
