"""MjSpec builder of the work cell: harness board, fixtures, two Pandas, overhead camera, cable.

The MuJoCo world frame *is* the board frame: origin at the board's lower-left corner seen from
above, on its top surface, x along the long edge, y across, z up. The two arms stand on the
long sides facing each other, ``leader`` at low y and ``follower`` at high y, their mounting
plane level with the board top. Each arm is example-robot-data's ``panda.urdf`` (see
:mod:`core.panda_asset`) with torque motors on the 7 arm joints, a force motor on the
(mimic-coupled) fingers, and the joint damping and armature that :mod:`core.control.robot_model`
gives Pinocchio, so both models stay the same multibody.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from core import panda_asset, validate
from core.control import robot_model
from core.errors import SceneError
from core.planning.layout import Layout
from core.sim.cable import CableHandle, CableParams, add_cable
from core.sim.clip import ClipHandle, ClipParams, entry_for_hold
from core.sim.clip_build import add_clip
from core.sim.layout_check import check_layout
from core.sim.reach import check_layout_reachable

ARM_NAMES: tuple[str, str] = ("leader", "follower")
CAMERA = "overhead"
CAMERA_SIZE_PX: tuple[int, int] = (640, 480)
#: Height of the overhead camera above the board, in [m]: above the arms working over it. At
#: 0.45 m (a 65 deg view, the Azure Kinect's narrow depth mode, just framing the board) the
#: arms' links near the lens could hide the whole cable while the arms worked at a clip.
CAMERA_HEIGHT_M = 1.2
FINGER_FORCE_LIMIT_N = 140.0  # Franka Hand peak force, both fingers together
FINGER_FRICTION = (1.5, 0.02, 0.002)  # rubber pads: sliding, torsional, rolling


@dataclass(frozen=True)
class BoardParams:
    """Geometry of the harness board and where the arms stand.

    Attributes:
        length: Board extent along x (the long edge), in [m].
        width: Board extent along y, in [m].
        thickness: Board thickness below its top surface, in [m].
        arm_spacing: Distance between the two arm bases across the board, in [m].
        mount_offset: Height of the arms' mounting plane above the board top, in [m].
        table_drop: How far the table around the board lies below the board top, in [m].
    """

    length: float = 0.7
    width: float = 0.4
    thickness: float = 0.02
    arm_spacing: float = 0.96
    mount_offset: float = 0.0
    table_drop: float = 0.02

    def __post_init__(self) -> None:
        validate.positive("board length", self.length)
        validate.positive("board width", self.width)
        validate.positive("board thickness", self.thickness)
        validate.non_negative("table_drop", self.table_drop)
        validate.in_range("mount_offset", self.mount_offset, -0.02, 0.02)
        if self.arm_spacing <= self.width:
            raise SceneError(
                f"arm_spacing {self.arm_spacing:g} m must exceed the board width {self.width:g} m"
            )

    @property
    def center(self) -> np.ndarray:
        """Board centre (3,) on its top surface, in [m]."""
        return np.array([self.length / 2, self.width / 2, 0.0])

    def base_pose(self, arm: str) -> np.ndarray:
        """``T_board_base`` (4, 4) of ``arm``: on its long side, x axis facing the other arm."""
        if arm not in ARM_NAMES:
            raise SceneError(f"unknown arm {arm!r}; valid: {ARM_NAMES}")
        sign = -1.0 if arm == ARM_NAMES[0] else 1.0
        yaw = -sign * math.pi / 2
        T = np.eye(4)
        T[:3, :3] = _rot_z(yaw)
        T[:3, 3] = self.center + [0.0, sign * self.arm_spacing / 2, self.mount_offset]
        return T

    def base_poses(self) -> dict[str, np.ndarray]:
        """``T_board_base`` (4, 4) of every arm, by name."""
        return {arm: self.base_pose(arm) for arm in ARM_NAMES}

    def inside(self, points_xy: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
        """Per point of ``points_xy`` (N, 2) [m], whether it lies ``margin_m`` inside the edges."""
        p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        return ((p[:, 0] >= margin_m) & (p[:, 0] <= self.length - margin_m)
                & (p[:, 1] >= margin_m) & (p[:, 1] <= self.width - margin_m))

    def overhang(self, points_xy: np.ndarray) -> float:
        """How far, in [m], the farthest of ``points_xy`` lies outside the board (0 if inside)."""
        p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        out_lo = np.maximum(-p, 0.0)
        out_hi = np.maximum(p - [self.length, self.width], 0.0)
        return float(np.max(np.linalg.norm(out_lo + out_hi, axis=1), initial=0.0))


@dataclass(frozen=True)
class ArmHandle:
    """Where one arm lives in the compiled model.

    Attributes:
        name: ``leader`` or ``follower``.
        T_board_base: Base pose in the board frame.  # (4, 4)
        qpos_adr: qpos addresses of the 9 joints (7 arm, 2 fingers).  # (9,)
        dof_adr: qvel/qfrc addresses of the 9 joints.  # (9,)
        arm_actuators: Actuator ids of the 7 joint torque motors.  # (7,)
        finger_actuator: Actuator id of the finger force motor.
        flange_body: Body id of ``panda_link8``.
        hand_bodies: Body ids of the hand and both fingers (the contact wrench's bodies).
    """

    name: str
    T_board_base: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    arm_actuators: np.ndarray
    finger_actuator: int
    flange_body: int
    hand_bodies: tuple[int, ...]


@dataclass(frozen=True)
class Scene:
    """A compiled work cell.

    Attributes:
        model: The compiled MuJoCo model (world frame = board frame).
        board: Board geometry.
        arms: Handles by arm name (``leader``, ``follower``).
        cable: The cable's handle, or None for a cell without cable.
        clips: One clip handle per layout fixture, in layout order.
        layout: The layout the fixtures came from, if any.
    """

    model: mujoco.MjModel
    board: BoardParams
    arms: dict[str, ArmHandle]
    cable: CableHandle | None = None
    clips: tuple[ClipHandle, ...] = ()
    layout: Layout | None = None


def build_scene(
    layout: Layout | None = None,
    *,
    board: BoardParams | None = None,
    cable: CableParams | None = None,
    clip: ClipParams | None = None,
    clip_by_id: Mapping[str, ClipParams] | None = None,
    cable_points: np.ndarray | None = None,
    timestep_s: float = 1e-3,
    check_reach: bool = True,
    grasp_equalities: bool = False,
) -> Scene:
    """Build and compile the work cell for ``layout``.

    Args:
        layout: Fixture layout in the board frame; None for a board without fixtures.
        board: Board geometry (default 0.7 m x 0.4 m).
        cable: Cable parameters; None for no cable.
        clip: Clip parameters of every fixture (default the paper's 2 cm clip).
        clip_by_id: Clip parameters of the fixtures whose clip differs from ``clip``, by
            fixture id (the routing cell's direction-holding assistive fixtures).
        cable_points: Polyline (N, 3) in [m] to lay the cable along; default straight along x,
            3 cm inside the leader's board edge, centred, its ends drooping onto the table.
        timestep_s: Physics timestep, in [s].
        check_reach: Check every fixture against both arms' top-down reach.
        grasp_equalities: Declare one inactive ``connect`` equality per arm, named
            ``<arm>/grasp`` (see :func:`grasp_equality_id`), between the arm's hand and a cable
            vertex; a grasp model retargets and activates it at run time (needs a cable).

    Returns:
        The compiled scene.

    Raises:
        SceneError: A shape or fixture overhangs the board, two fixtures overlap, a fixture is
            out of an arm's reach, or the cable is shorter than the shape.
    """
    board = board or BoardParams()
    clip = clip or ClipParams()
    if layout is not None:
        check_layout(layout, board, clip, cable, clip_by_id)
        if check_reach:
            check_layout_reachable(board, layout)
    spec = mujoco.MjSpec()
    spec.modelname = "clipwright_cell"
    set_physics_options(spec, timestep_s)
    add_board(spec, board)
    add_overhead_camera(spec, board)
    for name in ARM_NAMES:
        add_arm(spec, name, board.base_pose(name))
    fixtures = layout.fixtures if layout is not None else ()
    # A fixture's position is where its clip holds the cable, not the clip's mouth.
    params = {f.id: (clip_by_id or {}).get(f.id, clip) for f in fixtures}
    clips = tuple(
        add_clip(spec, f.id, entry_for_hold(f.position, f.opening, params[f.id]), f.opening,
                 params[f.id])
        for f in fixtures
    )
    cable_handle = _add_cable_and_grasps(spec, board, cable, cable_points, grasp_equalities)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise SceneError(f"the work cell does not compile: {exc}") from exc
    arms = {name: arm_handle(model, name, board.base_pose(name)) for name in ARM_NAMES}
    return Scene(model=model, board=board, arms=arms, cable=cable_handle, clips=clips,
                 layout=layout)


def _add_cable_and_grasps(spec: mujoco.MjSpec, board: BoardParams, cable: CableParams | None,
                          cable_points: np.ndarray | None,
                          grasp_equalities: bool) -> CableHandle | None:
    """The cable along ``cable_points`` (or the default lay) and the arms' grasp equalities.

    Raises:
        SceneError: Grasp equalities were asked for without a cable.
    """
    if cable is None:
        if grasp_equalities:
            raise SceneError("grasp equalities need a cable to attach to")
        return None
    points = default_cable_points(board, cable) if cable_points is None else cable_points
    handle = add_cable(spec, cable, np.asarray(points, dtype=float))
    if grasp_equalities:
        for name in ARM_NAMES:
            add_grasp_equality(spec, name, handle.vertex_body_names[0])
    return handle


def add_grasp_equality(spec: mujoco.MjSpec, arm: str, vertex_body: str) -> None:
    """An inactive ``connect`` equality ``<arm>/grasp`` from ``arm``'s hand to a cable vertex.

    Body 1 is the hand, body 2 the vertex body; the anchors are placeholders a grasp model
    overwrites (``eq_obj2id``, ``eq_data``) before it sets ``data.eq_active``. Near-hard rows
    (time constant two 1 ms steps) so a held vertex follows the fingers within a fraction of
    a millimetre.
    """
    spec.add_equality(
        name=f"{arm}/grasp", type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1=f"{arm}/{panda_asset.HAND_LINK}", name2=vertex_body, active=False,
        solref=[0.01, 1.0], solimp=[0.95, 0.99, 0.001, 0.5, 2.0],
    )


def grasp_equality_id(model: mujoco.MjModel, arm: str) -> int:
    """Id of ``arm``'s grasp equality (see :func:`add_grasp_equality`).

    Raises:
        SceneError: The scene was built without grasp equalities.
    """
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, f"{arm}/grasp")
    if index < 0:
        raise SceneError(f"the scene has no grasp equality for the {arm}; build it with "
                         "grasp_equalities=True")
    return index


def default_cable_points(board: BoardParams, cable: CableParams) -> np.ndarray:
    """A straight cable (2, 3) along x, 3 cm inside the leader's edge, resting on the board."""
    y = min(0.03, board.width / 2)
    x0 = board.length / 2 - cable.length_m / 2
    z = cable.radius_m
    return np.array([[x0, y, z], [x0 + cable.length_m, y, z]])


def panda_spec() -> mujoco.MjSpec:
    """A Panda as an MjSpec: the resolved URDF plus motors, damping and armature."""
    spec = mujoco.MjSpec.from_file(str(panda_asset.mujoco_urdf_path()))
    armature = robot_model.default_armature()
    damping = robot_model.default_damping()
    joints = panda_asset.ARM_JOINTS + panda_asset.FINGER_JOINTS
    for i, name in enumerate(joints):
        joint = spec.joint(name)
        joint.armature = float(armature[i])
        joint.damping = np.array([damping[i], 0.0, 0.0])
    for name in panda_asset.ARM_JOINTS:
        effort = float(spec.joint(name).actfrcrange[1])
        spec.add_actuator(
            name=f"{name}_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrllimited=True, ctrlrange=[-effort, effort],
        )
    spec.add_actuator(
        name="finger_motor", target=panda_asset.FINGER_JOINTS[0],
        trntype=mujoco.mjtTrn.mjTRN_JOINT, ctrllimited=True,
        ctrlrange=[-FINGER_FORCE_LIMIT_N, FINGER_FORCE_LIMIT_N],
    )
    for link in panda_asset.FINGER_LINKS:
        for geom in spec.body(link).geoms:
            if geom.contype:
                geom.friction = np.array(FINGER_FRICTION)
                geom.condim = 4
    spec.body(panda_asset.TCP_LINK).add_site(name="tcp", size=[0.005, 0, 0])
    return spec


def add_arm(spec: mujoco.MjSpec, name: str, T_board_base: np.ndarray) -> None:
    """Attach a Panda named ``name`` (prefix ``name/``) at ``T_board_base``."""
    frame = spec.worldbody.add_frame(
        pos=T_board_base[:3, 3], quat=_quat(T_board_base[:3, :3])
    )
    spec.attach(panda_spec(), prefix=f"{name}/", frame=frame)


def set_physics_options(spec: mujoco.MjSpec, timestep_s: float) -> None:
    """Options the flex cable and finger grasps need (discrete integrator, elliptic cone)."""
    opt = spec.option
    opt.timestep = validate.positive("timestep_s", timestep_s)
    opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = 10.0


def add_board(spec: mujoco.MjSpec, board: BoardParams) -> None:
    """The board (top face z = 0, lower-left corner at the origin) on a table plane."""
    half = [board.length / 2, board.width / 2, board.thickness / 2]
    spec.worldbody.add_geom(
        name="board", type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
        pos=[half[0], half[1], -half[2]], rgba=[0.55, 0.45, 0.35, 1.0],
    )
    spec.worldbody.add_geom(
        name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2.0, 2.0, 0.1],
        pos=[half[0], half[1], -board.table_drop], rgba=[0.3, 0.3, 0.32, 1.0],
    )
    spec.worldbody.add_light(name="sun", pos=[half[0], half[1], 2.0], dir=[0, 0, -1])


def add_overhead_camera(spec: mujoco.MjSpec, board: BoardParams) -> None:
    """A camera ``CAMERA_HEIGHT_M`` above the board centre, looking straight down.

    Its field of view frames the board with a 10 % margin, so the board's resolution does not
    depend on the height; the height keeps the lens above the arms' links, which near the lens
    hide far more of the board than their own size.
    """
    aspect = CAMERA_SIZE_PX[0] / CAMERA_SIZE_PX[1]
    margin = 1.1
    half_v = math.atan(margin * max(board.width / 2, board.length / 2 / aspect)
                       / CAMERA_HEIGHT_M)
    spec.worldbody.add_camera(
        name=CAMERA, pos=board.center + [0.0, 0.0, CAMERA_HEIGHT_M],
        fovy=math.degrees(2.0 * half_v),
        resolution=list(CAMERA_SIZE_PX),
    )
    spec.visual.global_.offwidth = max(spec.visual.global_.offwidth, CAMERA_SIZE_PX[0])
    spec.visual.global_.offheight = max(spec.visual.global_.offheight, CAMERA_SIZE_PX[1])


def arm_handle(model: mujoco.MjModel, name: str, T_board_base: np.ndarray) -> ArmHandle:
    """Look up the ids of arm ``name`` in a compiled model."""
    joints = panda_asset.ARM_JOINTS + panda_asset.FINGER_JOINTS
    jid = [model.joint(f"{name}/{j}").id for j in joints]
    return ArmHandle(
        name=name,
        T_board_base=np.asarray(T_board_base, dtype=float),
        qpos_adr=model.jnt_qposadr[jid].copy(),
        dof_adr=model.jnt_dofadr[jid].copy(),
        arm_actuators=np.array(
            [model.actuator(f"{name}/{j}_motor").id for j in panda_asset.ARM_JOINTS]
        ),
        finger_actuator=model.actuator(f"{name}/finger_motor").id,
        flange_body=model.body(f"{name}/{panda_asset.FLANGE_LINK}").id,
        hand_bodies=tuple(
            model.body(f"{name}/{b}").id
            for b in (panda_asset.HAND_LINK, *panda_asset.FINGER_LINKS)
        ),
    )


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _quat(R: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, dtype=float).reshape(-1))
    return q
