"""The Execution panel's traces: f_u, |f|, T and C along a run, and each clip's state per frame.

A live simulated run reports the skill's own status with each frame (:mod:`workbench.clip_run`,
:mod:`workbench.route_run`). A recording stores wrenches and cable vertices, not the skill's
status, so for a replay the status is estimated again with the skill's estimator
(:mod:`core.skills.status`). The clip being worked
on is the first one, in layout order, that is not yet seated: the routing task fixes clips in
order along the shape. A clip counts as seated while the cable's polyline passes within
``SEAT_TOLERANCE_M`` of its position in the board plane, where the clip holds the cable (its
mouth stands out from there, :func:`core.sim.clip.entry_for_hold`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.planning.layout import Fixture, Layout
from core.sim.clip import ClipParams, entry_for_hold
from core.skills.clip_fixing import ClipFixingParams
from core.skills.status import DloStatusEstimator, StatusThresholds, opening_force_N
from core.skills.task import ClipTask
from core.tasks.route_params import routing_clip
from workbench.recording import Frame

SEAT_TOLERANCE_M = 0.005


@dataclass(frozen=True)
class StatusSample:
    """The status of one frame.

    Attributes:
        t: Time, in [s].
        f_u: Leader force along the active clip's opening u, in [N] (> 0 while it resists).
        f_norm: Magnitude of the leader's external force, in [N].
        tensity: T, the cable is taut.
        contact: C, the cable touches the active clip.
        active: Id of the clip being worked on, or "" when all are seated.
        seated: Per fixture, whether the cable is seated in it.
    """

    t: float
    f_u: float
    f_norm: float
    tensity: bool
    contact: bool
    active: str
    seated: tuple[bool, ...]


def fixture_tangent(layout: Layout, fixture: Fixture) -> np.ndarray:
    """The clip's axis at ``fixture`` (:meth:`Layout.fixture_tangent`), in 3-D.  # (3,)."""
    d = layout.fixture_tangent(fixture)
    return np.array([d[0], d[1], 0.0])


def seated_flags(layout: Layout, cable_board: np.ndarray) -> tuple[bool, ...]:
    """Whether the cable ``(N, 3)`` [m] is seated in each fixture of ``layout``."""
    if not layout.fixtures:
        return ()
    a, b = cable_board[:-1, :2], cable_board[1:, :2]  # segments (N-1, 2)
    ab = b - a
    p = layout.fixture_positions[:, None, :]  # (F, 1, 2)
    s = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=1), 1e-18), 0, 1)
    d = np.linalg.norm(a + s[..., None] * ab - p, axis=2).min(axis=1)
    return tuple(bool(v) for v in d <= SEAT_TOLERANCE_M)


class StatusTracker:
    """Frame-by-frame status over one run (stateful through the estimator's hysteresis)."""

    def __init__(
        self,
        layout: Layout,
        thresholds: StatusThresholds | None = None,
        clip: ClipParams | None = None,
    ) -> None:
        """Track ``layout``'s clips (of ``clip``'s geometry) with the skill's ``thresholds``."""
        self._layout = layout
        self._thresholds = thresholds or ClipFixingParams().thresholds
        clip = clip or routing_clip()
        self._tasks = [
            ClipTask(
                entry_world=np.array([*entry_for_hold(fx.position, fx.opening, clip), 0.0]),
                opening_world=np.array([*fx.opening, 0.0]),
                tangent_world=fixture_tangent(layout, fx),
            )
            for fx in layout.fixtures
        ]
        self._estimators = [DloStatusEstimator(task, self._thresholds) for task in self._tasks]

    def update(self, frame: Frame) -> StatusSample:
        """The status at ``frame``; call in time order."""
        seated = seated_flags(self._layout, frame.cable_board)
        force = np.asarray(frame.wrench_leader[:3], dtype=float)
        f_norm = float(np.linalg.norm(force))
        pending = [i for i, s in enumerate(seated) if not s]
        if not pending:
            return StatusSample(frame.t, 0.0, f_norm, False, False, "", seated)
        k = pending[0]
        status = self._estimators[k].update(self._tasks[k].entry_world, force)
        return StatusSample(
            t=frame.t,
            f_u=opening_force_N(self._tasks[k], force),
            f_norm=f_norm,
            tensity=status.tensity,
            contact=status.contact,
            active=self._layout.fixtures[k].id,
            seated=seated,
        )
