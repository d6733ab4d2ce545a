"""The perceiver: S_t from the overhead RGB-D camera, and what a run does when a look fails.

The tracker (:class:`core.perception.cable_tracker.CableTracker`) segments the cable in the
colour image and measures its height from the depth image. The leader's arm hides much of the
cable it carries; with the paper's single-cable assumption the visible path is carried on to
the head in the leader's fingers, whose position the arm's kinematics give
(:func:`core.tasks.routing.paths.bridge_to`).

When a look fails (the tracker raises PerceptionError, e.g. an arm hides the cable), the last
estimate is carried forward: the cable has not moved except where the grasps moved it, so the
last S_t's free span past the last support is moved as the leader moved the head since that
estimate (:func:`core.tasks.routing.paths.carry_with_grasp`; switch ``kinematic_carry``) and
bridged again to the head's present position. Before any look has succeeded there
is no estimate to carry; the estimate is then the kinematic one: the cable runs through the
supports known to hold it (the assistive fixture, the clips believed fixed) to the head in the
leader's fingers, straight in plan and sagging under its weight by the planner's sag model
between them (a taut chord put the follower's grasp and the held height the span's sag too
high). Every look, failure and carried estimate is counted
(:class:`PerceptionStats`). Without perception (``use_perception`` off) S_t is the simulator's
vertices, and every such read is counted as an oracle read.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from core.errors import PerceptionError
from core.perception.cable_tracker import CableTracker, TrackerParams
from core.perception.rgbd import look_renderer, render_rgbd
from core.planning.sag import SagModel
from core.sim.cell import Cell
from core.sim.scene import CAMERA, CAMERA_SIZE_PX, Scene
from core.tasks.routing.paths import bridge_kept, bridge_to, carry_with_grasp

#: Margin inside the board's edges within which the camera's S_t is taken, in [m].
BOARD_INSET_M = 0.012


@dataclass(frozen=True)
class PerceptionStats:
    """What the run's perception did.

    Attributes:
        looks: Camera looks (renders and trackings).
        failures: Looks whose tracking failed.
        carried: Failed looks answered by the last estimate carried forward.
        oracle_reads: Reads of the simulator's cable vertices as S_t (0 with perception on).
    """

    looks: int = 0
    failures: int = 0
    carried: int = 0
    oracle_reads: int = 0

    def to_dict(self) -> dict:
        """The run JSON's ``perception`` object (the carried estimates are in the events)."""
        return {"looks": self.looks, "failures": self.failures,
                "oracle_reads": self.oracle_reads}


def kinematic_estimate(supports: np.ndarray, head: np.ndarray | None, step_m: float,
                       sag: SagModel | None = None, floor_z_m: float = -math.inf) -> np.ndarray:
    """The cable (N, 3) [m] through ``supports`` (K, 3) to ``head`` (3,), ``step_m`` apart.

    Each span is straight in plan; with a ``sag`` model it hangs below its chord by the
    model's midspan sag for its plan length in the clamped beam's profile 16 s^2 (1 - s)^2
    (s the fraction along the span), never below ``floor_z_m`` (the cable lying on the board).
    """
    points = np.asarray(supports, dtype=float).reshape(-1, 3)
    if head is not None:
        points = np.vstack([points, np.asarray(head, dtype=float)[None]])
    out = [points[:1]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step_m))
        s = np.arange(1, n + 1)[:, None] / n
        span = a + (b - a) * s
        if sag is not None:
            depth = float(sag.sag(float(np.linalg.norm(b[:2] - a[:2]))))
            span[:, 2] -= depth * 16.0 * (s[:, 0] * (1.0 - s[:, 0])) ** 2
            span[:, 2] = np.maximum(span[:, 2], floor_z_m)
        out.append(span)
    return np.vstack(out)


class Perceiver:
    """S_t for the router: the camera's estimate, or the simulator's without perception.

    Args:
        cell: The routing cell (rendered by the camera).
        scene: Its scene (the cable's colour, the board).
        entry_height_m: Height of the clips' entry plane, the tracker's fallback height.
        use_perception: Look with the camera; off: read the simulator's vertices.
        kinematic_carry: A failed look moves the carried S_t with the grasp (see the module).
        sag: The sag model of the kinematic estimate's spans (None: taut chords).
    """

    def __init__(self, cell: Cell, scene: Scene, entry_height_m: float,
                 use_perception: bool, kinematic_carry: bool = True, *,
                 sag: SagModel | None = None) -> None:
        self.cell = cell
        self.scene = scene
        self.entry_height_m = entry_height_m
        self.use_perception = use_perception
        self.kinematic_carry = kinematic_carry
        self.sag = sag
        #: Where the head was when :attr:`shape` was estimated (3,) [m], None if not held.
        self._shape_head: np.ndarray | None = None
        self.stats = PerceptionStats()
        #: The last S_t, tail to head, board frame (N, 3) [m]; None before the first look.
        self.shape: np.ndarray | None = None
        #: Which points of :attr:`shape` the camera saw in the last look (N,): False on a
        #: tracker's bridge across an occlusion, the chord to the head, a carried estimate.
        self.observed: np.ndarray | None = None
        self._renderer: mujoco.Renderer | None = None
        self._tracker: CableTracker | None = None

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _oracle_read_true_cable(self) -> np.ndarray:
        """The simulator's true cable vertices as S_t (``--no-perception`` only), counted.

        An oracle: a real cell has no such reading. It exists to separate perception's errors
        from the router's; every read is counted in ``stats.oracle_reads``.
        """
        self.stats = dataclasses.replace(self.stats, oracle_reads=self.stats.oracle_reads + 1)
        return np.array(self.cell.state().cable_vertices)

    def look(self, head: np.ndarray | None, holding: bool,
             supports: np.ndarray) -> tuple[np.ndarray, str | None]:
        """S_t now (N, 3) [m], and why the camera's look failed (None if it did not).

        Args:
            head: Where the head is known to be (3,) [m]: the leader's TCP while it holds the
                cable, where it was laid down otherwise; None if unknown.
            holding: The leader holds the head (S_t is bridged to it).
            supports: The points known to hold the cable, tail to head (K >= 1, 3) [m]: the
                kinematic estimate's polyline before the head.
        """
        if not self.use_perception:
            self.shape = self._oracle_read_true_cable()
            self.observed = np.ones(len(self.shape), dtype=bool)
            return self.shape, None
        tracker = self._ensure_tracker()
        self.stats = dataclasses.replace(self.stats, looks=self.stats.looks + 1)
        try:
            frame = render_rgbd(self._renderer, self.cell.data, CAMERA)
            observation = tracker.observe(
                frame.rgb, head_hint_board=None if head is None else head[:2],
                region_board=self.board_region(), depth_m=frame.depth_m,
            )
            shape = observation.points_board[::-1]
            observed = np.array(observation.observed[::-1], dtype=bool)
            failure = None
        except PerceptionError as exc:
            self.stats = dataclasses.replace(self.stats, failures=self.stats.failures + 1,
                                             carried=self.stats.carried + 1)
            failure = str(exc)
            shape = self.shape
            if shape is None:
                shape = kinematic_estimate(supports, head, tracker.params.step_m, self.sag,
                                           self.scene.cable.params.radius_m)
                failure = f"{failure}; the kinematic estimate through the supports is used"
            elif self.kinematic_carry and holding and head is not None \
                    and self._shape_head is not None:
                shape = carry_with_grasp(shape, supports[-1], self._shape_head, head)
            observed = np.zeros(len(shape), dtype=bool)
        if holding and head is not None:
            kept = bridge_kept(shape, head, tracker.params.step_m)
            shape = bridge_to(shape, head, tracker.params.step_m)
            observed = np.r_[observed[:kept], np.zeros(len(shape) - kept, dtype=bool)]
        self.shape = np.array(shape)
        self.observed = observed
        self._shape_head = np.array(head, dtype=float) if holding and head is not None else None
        return self.shape, failure

    def count_carried(self) -> None:
        """Count an estimate the router carried forward instead of a look it did not believe."""
        self.stats = dataclasses.replace(self.stats, carried=self.stats.carried + 1)

    def board_region(self) -> np.ndarray:
        """The board's top, inset by ``BOARD_INSET_M``: where S_t is looked for (4, 2) [m].

        The cable's reserve lies on the table beyond the board's edge; mapped to the clips'
        entry plane it would land far from where it is, and chained to the piece on the board
        it would pull the path's ordering off. The inset keeps the table just outside the
        board, which appears inside the board's outline at the entry plane's height, out.
        """
        b, m = self.scene.board, BOARD_INSET_M
        return np.array([[m, m], [b.length - m, m], [b.length - m, b.width - m],
                         [m, b.width - m]])

    def _ensure_tracker(self) -> CableTracker:
        if self._tracker is None:
            # No shadows: the hue segmentation does not need them and they are most of a
            # software-GL frame (docs/performance.md, section 6).
            self._renderer = look_renderer(self.cell.model, CAMERA_SIZE_PX)
            base = CableTracker.for_cable(self.cell.model, self.cell.data, CAMERA,
                                          self.scene.cable)
            params = dataclasses.replace(base.params, height_m=self.entry_height_m)
            self._tracker = CableTracker(base.camera, TrackerParams(**{
                f.name: getattr(params, f.name) for f in dataclasses.fields(TrackerParams)
            }))
        return self._tracker
