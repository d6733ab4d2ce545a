"""The clip experiment's start: both arms grasp the cable either side of one 2 cm clip.

The cell: one fixture at the board centre opening along +x (the cable enters moving along -x),
the cable laid straight along y in front of its mouth at the height of the clip's entry (the
clip platform's height z_f plus the lower lip), the leader grasping it on the low-y side, the
follower on the high-y side, farther from the clip than the leader.

The cable is a 0.2 m piece in 20 elements of 10 mm (the default 1 m cable has 40 of 25 mm)
with the default's radius, density and stiffness, the parts beyond the grippers cut short (their
only effect on the clip would be their weight, which the grippers carry).

The grasp is real finger contact (elliptic cone, impratio 10): the arms start with their TCPs on
the cable's axis, the cable's weight is carried by an applied force on its vertices (an operator
holding it in place) while the fingers close at ``grasp_speed_m_s`` and press with
``grasp_force_N``, and the support is removed once both grippers report a grasp. The fingers'
contacts and their mimic coupling are made near-hard first (:mod:`core.sim.finger_contacts`): with
MuJoCo's default softness the constraint stiffness scales with the tiny vertex mass, and the
fingers close straight through a flex cable. Since the fingers hold the cable by contact, the
cell's "true" wrench (contacts on the hand and fingers) includes the cable's force on them.
The two grasps stand far enough apart that the wrists (links 6 and 7, whose contacts the true
wrench does not count) never touch.

Pose errors for the robustness trials move and turn the real clip while the arms, the cable and
the skill's task keep the nominal clip.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from core import validate
from core.control.gripper import GripperCommand
from core.control.wrench_estimator import EstimatorParams
from core.errors import SceneError
from core.planning.layout import CurvatureProfile, Fixture, Layout
from core.planning.params import PlanParams
from core.sim.cable import CableParams
from core.sim.cell import Cell, CellConfig
from core.sim.cell_state import ArmCommand, CellState
from core.sim.clip import ClipHandle, ClipParams
from core.sim.finger_contacts import harden_grippers
from core.sim.scene import Scene, build_scene
from core.skills.task import ClipTask

#: Where the fixture stands on the default 0.7 m x 0.4 m board, board frame, in [m].
CLIP_XY_M = (0.35, 0.2)
#: Nominal opening u: +x, so the cable runs along y and the top-down fingers close across it.
OPENING = (1.0, 0.0)
FIXTURE_ID = "F1"
#: Half the finger pads' extent along the cable, in [m].
FINGER_HALF_WIDTH_M = 0.00875
#: Least gap between a finger pad and the nominal clip's side, in [m] (room for pose errors).
FINGER_CLEARANCE_M = 0.005
#: Closest the two top-down TCPs may stand along y before the wrists (links 6, 7) touch, [m].
MIN_ARM_SPACING_M = 0.085
#: A grasp holds if the cable's axis passes this close to the TCP, in [m].
GRASP_TOLERANCE_M = 0.002


def _cell_config() -> CellConfig:
    # Observer bandwidth 300/s instead of the cell's 100/s: at 100/s the estimate lags the
    # force rise at the lips and misses the true contact force by 0.55 N RMS in the
    # contact-aware run, at 300/s by 0.28 N (issue target: 0.5 N).
    return CellConfig(estimator=EstimatorParams(observer_gain=300.0))


def _short_cable() -> CableParams:
    return CableParams(length_m=0.2, n_segments=20)


@dataclass(frozen=True)
class ClipSetupParams:
    """The experiment's cable, clip, grasp and (for the trials) the clip's pose error.

    Attributes:
        cable: The cable (default a 0.2 m piece of the default cable, see the module docstring).
        clip: The clip (default the paper's 2 cm clip).
        leader_offset_m: Distance of the leader's grasp from the clip along the cable, in [m].
        follower_offset_m: Distance of the follower's grasp from the clip, in [m]; farther than
            the leader's, so the leader, whose force the skill reads, carries the larger share
            of the clip's force, and the two wrists stay clear of each other.
        standoff_m: Gap between the cable's surface and the nominal clip's lips, in [m].
        clip_error_m: Displacement (x, y) of the real clip from the nominal one, in [m].
        clip_error_rad: Rotation of the real clip about z from the nominal one, in [rad].
        grasp_force_N: Force each finger presses with, in [N].
        grasp_speed_m_s: Closing speed of the fingers, in [m/s].
        grasp_timeout_s: Time the fingers get to close on the cable, in [s].
        settle_s: Time the grasped cable settles after its support is removed, in [s].
        cell: Rates, gains and sensing options of the cell (its home TCPs are set here); the
            wrench observer's bandwidth is raised to 300/s.
    """

    cable: CableParams = field(default_factory=_short_cable)
    clip: ClipParams = field(default_factory=ClipParams)
    leader_offset_m: float = 0.03
    follower_offset_m: float = 0.06
    standoff_m: float = 0.004
    clip_error_m: tuple[float, float] = (0.0, 0.0)
    clip_error_rad: float = 0.0
    grasp_force_N: float = 20.0
    grasp_speed_m_s: float = 0.1
    grasp_timeout_s: float = 1.5
    settle_s: float = 0.2
    cell: CellConfig = field(default_factory=_cell_config)

    def __post_init__(self) -> None:
        validate.positive("standoff_m", self.standoff_m)
        validate.in_range("clip_error_rad", self.clip_error_rad, -math.pi / 6, math.pi / 6)
        validate.positive("grasp_force_N", self.grasp_force_N)
        validate.positive("grasp_speed_m_s", self.grasp_speed_m_s)
        validate.positive("grasp_timeout_s", self.grasp_timeout_s)
        validate.non_negative("settle_s", self.settle_s)
        error = np.asarray(self.clip_error_m, dtype=float)
        if error.shape != (2,) or not np.all(np.isfinite(error)):
            raise SceneError(f"clip_error_m must be a finite (dx, dy), got {self.clip_error_m}")
        object.__setattr__(self, "clip_error_m", (float(error[0]), float(error[1])))
        nearest = self.clip.outer_half_width_m + FINGER_HALF_WIDTH_M + FINGER_CLEARANCE_M
        for name in ("leader_offset_m", "follower_offset_m"):
            offset = validate.positive(name, getattr(self, name))
            if offset < nearest:
                raise SceneError(
                    f"{name} ({offset:g} m) brings the finger pads closer than "
                    f"{FINGER_CLEARANCE_M * 1000:g} mm to the {self.clip.width_m * 1000:.0f} mm "
                    f"wide clip; use >= {nearest:.4f} m"
                )
            if offset + FINGER_HALF_WIDTH_M + 0.01 > self.cable.length_m / 2:
                raise SceneError(
                    f"{name} ({offset:g} m) leaves less than 1 cm of the "
                    f"{self.cable.length_m:g} m cable beyond the gripper"
                )
        if self.leader_offset_m + self.follower_offset_m < MIN_ARM_SPACING_M:
            raise SceneError(
                f"grasps {self.leader_offset_m + self.follower_offset_m:g} m apart bring the "
                f"two wrists into contact; keep them >= {MIN_ARM_SPACING_M:g} m apart"
            )


@dataclass(frozen=True, eq=False)
class ClipSetup:
    """A prepared start: the cell with both grippers holding the cable in front of the clip.

    The cell is the one mutable part; run each strategy on its own :meth:`fork` so that all
    start from the same state.

    Attributes:
        cell: The work cell after the grasp has settled.
        task: The skill's task, from the nominal clip and the two grasps.
        clip: The real clip (with any pose error).
        params: What was set up.
    """

    cell: Cell
    task: ClipTask
    clip: ClipHandle
    params: ClipSetupParams

    def fork(self) -> Cell:
        """An independent copy of the prepared cell (MuJoCo and controller state)."""
        return copy.deepcopy(self.cell)


def nominal_task(entry_board: np.ndarray, tangent_board: np.ndarray) -> ClipTask:
    """The skill's task for the nominal clip entry (3,) and the cable tangent (2,) on the board."""
    return ClipTask.on_board(np.eye(4), entry_board, np.asarray(OPENING), tangent_board)


def experiment_layout(params: ClipSetupParams, position_xy: np.ndarray, opening: np.ndarray
                      ) -> Layout:
    """A one-fixture layout: a straight shape along y through the clip at ``position_xy``."""
    half = params.cable.length_m / 2 - 0.01
    points = np.array([[CLIP_XY_M[0], CLIP_XY_M[1] - half], [CLIP_XY_M[0], CLIP_XY_M[1] + half]])
    zeros = np.zeros(2)
    fixture = Fixture(FIXTURE_ID, position_xy, half, opening, "curvature")
    return Layout(
        points=points, length=2 * half, params=PlanParams(),
        curvature=CurvatureProfile(np.array([0.0, 2 * half]), zeros, zeros),
        fixtures=(fixture,), shape_cost=0.0, converged=True, max_span=2 * half,
    )


def build_clip_scene(params: ClipSetupParams) -> tuple[Scene, np.ndarray, np.ndarray]:
    """The cell's scene with the real clip, the cable laid along y in front of the nominal clip.

    Returns:
        The scene, the nominal entry (3,) and the cable's axis x of the layout, in [m].
    """
    cable = params.cable
    clip = params.clip
    nominal_xy = np.asarray(CLIP_XY_M)
    c, s = math.cos(params.clip_error_rad), math.sin(params.clip_error_rad)
    opening = np.array([[c, -s], [s, c]]) @ np.asarray(OPENING)
    # A layout's fixture is where the clip holds the cable; the clip's mouth stands
    # hold_depth_m out from it (core.sim.clip.entry_for_hold), at the nominal entry plus the
    # placement error.
    mouth_xy = nominal_xy + params.clip_error_m
    layout = experiment_layout(params, mouth_xy - clip.hold_depth_m * opening, opening)
    # The entry's height depends only on the clip's parameters, not on its pose.
    base = clip.lip_radius_m * 2 + clip.jaw_travel_m + clip.entry_gap_m / 2
    entry = np.array([*nominal_xy, clip.platform_height_m + base])
    x = entry[0] + clip.lip_radius_m + cable.radius_m + params.standoff_m
    half = cable.length_m / 2
    points = np.array([[x, nominal_xy[1] - half, entry[2]], [x, nominal_xy[1] + half, entry[2]]])
    scene = build_scene(layout, cable=cable, clip=clip, cable_points=points)
    return scene, entry, np.array([x, entry[2]])


def prepare_clip_setup(params: ClipSetupParams | None = None) -> ClipSetup:
    """Build the cell and grasp the cable with both arms (see the module docstring).

    Raises:
        SceneError: A gripper did not close on the cable in time, or the cable slipped out.
    """
    p = params or ClipSetupParams()
    scene, entry, (x, z) = build_clip_scene(p)
    harden_grippers(scene)
    y = entry[1]
    homes = {
        "leader": (float(x), y - p.leader_offset_m, float(z)),
        "follower": (float(x), y + p.follower_offset_m, float(z)),
    }
    config = dataclasses.replace(p.cell, home_tcp=homes)
    cell = Cell(scene, config)
    grasp_cable(cell, p)
    tangent = np.array(homes["leader"][:2]) - np.array(homes["follower"][:2])
    task = nominal_task(entry, tangent / np.linalg.norm(tangent))
    return ClipSetup(cell=cell, task=task, clip=scene.clips[0], params=p)


def grasp_cable(cell: Cell, params: ClipSetupParams) -> CellState:
    """Close both grippers on the cable while its weight is carried, then let it hang on them.

    Raises:
        SceneError: A gripper did not report a grasp within ``grasp_timeout_s``, or afterwards
            the cable's axis is more than :data:`GRASP_TOLERANCE_M` from a TCP.
    """
    scene = cell.scene
    model, data = cell.model, cell.data
    bodies = np.array([model.body(n).id for n in scene.cable.vertex_body_names])
    weight = -model.body_mass[bodies] * model.opt.gravity[2]
    data.xfrc_applied[bodies, 2] = weight
    command = GripperCommand.grasp(force_N=params.grasp_force_N, speed_m_s=params.grasp_speed_m_s)
    for arm in ("leader", "follower"):
        cell.set_command(arm, ArmCommand(gripper=command))
    state = cell.state()
    ticks = round(params.grasp_timeout_s / cell.config.control_dt_s)
    for _ in range(ticks):
        state = cell.step()
        if state.leader.gripper.grasped and state.follower.gripper.grasped:
            break
    else:
        widths = {a: round(state.arm(a).gripper.width_m * 1000, 2) for a in ("leader", "follower")}
        raise SceneError(
            f"the grippers did not close on the cable within {params.grasp_timeout_s:g} s "
            f"(finger openings in mm: {widths})"
        )
    data.xfrc_applied[bodies, 2] = 0.0
    state = cell.run(params.settle_s)
    for arm in ("leader", "follower"):
        gap = _distance_to_polyline(state.arm(arm).tcp_position, state.cable_vertices)
        if gap > GRASP_TOLERANCE_M or not state.arm(arm).gripper.grasped:
            raise SceneError(
                f"the {arm}'s grasp did not hold: the cable's axis is {gap * 1000:.1f} mm from "
                f"its TCP (tolerance {GRASP_TOLERANCE_M * 1000:g} mm)"
            )
    return state


def _distance_to_polyline(point: np.ndarray, vertices: np.ndarray) -> float:
    """Shortest distance from ``point`` (3,) to the polyline ``vertices`` (V, 3), in [m]."""
    a, b = vertices[:-1], vertices[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    closest = a + t[:, None] * ab
    return float(np.linalg.norm(closest - point, axis=1).min())

