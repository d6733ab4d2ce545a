"""How an arm takes hold of the cable and lets it go: the grasp model behind the task planner.

:class:`GraspModel` is the switchable interface. :class:`EqualityGrasp` (the routing default)
is a documented simplification: the fingers close to the cable's width without touching it and,
if the cable lies between them within a tolerance, a MuJoCo ``connect`` equality ties its
nearest vertex to the hand. :class:`FingerGrasp` is real finger contact:
the Franka Hand closes with a force limit, and the hold is the fingers' friction on the flex
cable (elliptic cone, impratio 10, the finger contacts and their mimic coupling made near-hard
as in :func:`core.sim.finger_contacts.harden_grippers`). A grasp counts as made when the
gripper reports it (fingers stalled at the force limit, open wider than 0.5 mm): what a robot
can sense, no simulator ground truth. Closing on nothing ends with the fingers shut, a miss.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import mujoco
import numpy as np

from core import validate
from core.control.gripper import GripperCommand
from core.errors import ParameterError
from core.shape.curve import point_to_polyline
from core.sim.cell import Cell
from core.sim.cell_state import ArmCommand
from core.sim.finger_contacts import harden_grippers
from core.sim.scene import Scene, grasp_equality_id

#: Finger opening below which a closing gripper holds nothing, in [m].
EMPTY_WIDTH_M = 5e-4
#: Length of the finger pads above the TCP (the fingertips' midpoint), in [m].
PAD_LENGTH_M = 0.018
#: The fingers' only contact bit under :class:`EqualityGrasp`; everything but the cable has it.
FINGER_CONTACT_BIT = 4


@dataclass(frozen=True)
class GraspParams:
    """Finger commands of a grasp.

    Attributes:
        force_N: Force each finger presses with, in [N].
        close_speed_m_s: Closing speed of the fingers, in [m/s].
        open_speed_m_s: Opening speed on release, in [m/s].
        open_width_m: Opening a release goes to, in [m].
        timeout_s: Time a grasp may take before it counts as missed, in [s].
    """

    force_N: float = 20.0
    close_speed_m_s: float = 0.1
    open_speed_m_s: float = 0.1
    open_width_m: float = 0.06
    timeout_s: float = 1.2

    def __post_init__(self) -> None:
        validate.positive("force_N", self.force_N)
        validate.positive("close_speed_m_s", self.close_speed_m_s)
        validate.positive("open_speed_m_s", self.open_speed_m_s)
        validate.in_range("open_width_m", self.open_width_m, 0.01, 0.08)
        validate.positive("timeout_s", self.timeout_s)


def fingertip_depth_m(scene: Scene, arm: str) -> float:
    """How far the fingers' collision geometry reaches below the TCP along the tool z, in [m].

    The URDF's ``panda_hand_tcp`` sits between the fingertips' pads, not at their ends: the
    finger boxes reach about 9.5 mm further (measured on example-robot-data's hand). That is
    how low a TCP may go above a surface, and how far below it the fingers still enclose a
    cable. Read from the model at its reference pose (the depth does not depend on the
    opening).
    """
    model = scene.model
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    site = model.site(f"{arm}/tcp").id
    R_tcp, p_tcp = data.site_xmat[site].reshape(3, 3), data.site_xpos[site]
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    depth = 0.0
    for body in scene.arms[arm].hand_bodies[1:]:
        for g in np.flatnonzero((model.geom_bodyid == body) & (model.geom_contype > 0)):
            centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            world = data.geom_xpos[g] + (centre + corners * half) @ data.geom_xmat[g].reshape(
                3, 3).T
            depth = max(depth, float(((world - p_tcp) @ R_tcp[:, 2]).max()))
    return depth


class GraspModel(ABC):
    """Closes and opens one arm's hold on the cable; the cell is stepped by the caller."""

    def __init__(self, params: GraspParams | None = None) -> None:
        self.params = params or GraspParams()

    @abstractmethod
    def prepare(self, scene: Scene) -> None:
        """Adjust the compiled scene once, before the cell is made (contact parameters)."""

    @abstractmethod
    def close(self, cell: Cell, arm: str) -> None:
        """Start closing ``arm``'s gripper on the cable."""

    @abstractmethod
    def open(self, cell: Cell, arm: str) -> None:
        """Start releasing the cable."""

    @abstractmethod
    def outcome(self, cell: Cell, arm: str) -> bool | None:
        """After :meth:`close`: True held, False missed, None still closing."""

    def holding(self, cell: Cell, arm: str) -> bool:
        """Whether ``arm`` holds the cable now (default: the gripper's own report)."""
        return cell.state().arm(arm).gripper.grasped

    def hold_wrench(self, model: mujoco.MjModel, data: mujoco.MjData, arm: str) -> np.ndarray:
        """Wrench (6,) [N, N m] the hold itself puts on ``arm``'s hand, at its flange, board axes.

        Contacts are counted by the cell; a model that holds by other means (an equality) adds
        its force here so the cell's "true" wrench stays complete. Zero by default.
        """
        del model, data, arm
        return np.zeros(6)


class FingerGrasp(GraspModel):
    """Real finger contact (see the module docstring)."""

    def prepare(self, scene: Scene) -> None:
        """Make the finger contacts and the finger mimic coupling near-hard."""
        harden_grippers(scene)

    def close(self, cell: Cell, arm: str) -> None:
        """Close with the grasp force limit."""
        p = self.params
        command = GripperCommand.grasp(force_N=p.force_N, speed_m_s=p.close_speed_m_s)
        cell.set_command(arm, ArmCommand(T_board_tcp=cell.state().arm(arm).T_board_target,
                                         gripper=command))

    def open(self, cell: Cell, arm: str) -> None:
        """Open to the release width."""
        p = self.params
        command = GripperCommand(p.open_width_m, p.open_speed_m_s)
        cell.set_command(arm, ArmCommand(T_board_tcp=cell.state().arm(arm).T_board_target,
                                         gripper=command))

    def outcome(self, cell: Cell, arm: str) -> bool | None:
        """The gripper's own report: grasped, or shut on nothing."""
        gripper = cell.state().arm(arm).gripper
        if gripper.grasped:
            return True
        if gripper.width_m < EMPTY_WIDTH_M:
            return False
        return None


class EqualityGrasp(GraspModel):
    """A grasp held by a ``connect`` equality instead of finger friction (a simplification).

    Why: finger friction on the 1-D flex cable held in the clip-fixing experiment, but in the
    routing cell it lost the cable or made the simulation diverge as the fingers came down on
    it. So the fingers do not touch the cable at all (their contact bits are cleared against
    the cable's; they still touch everything else), close to the cable's diameter, and then the
    grasp is decided geometrically: if the cable's centre line passes within ``tolerance_m`` of
    the pads' mid-line (from the fingers' ends, :func:`fingertip_depth_m` below the TCP, to
    ``PAD_LENGTH_M`` above it), the cable vertex nearest to it is tied to the hand at its
    current offset (no jump) by the arm's pre-declared equality (see
    :func:`core.sim.scene.add_grasp_equality`); otherwise the grasp is missed. What this does
    not model: slip, and the fingers' constraint of the cable's direction (the held vertex can
    pivot). The equality's force is reported by :meth:`hold_wrench`, so the cell's true wrench
    includes it, and the joint-torque wrench observer sees it through the arm's dynamics.

    Args:
        params: Finger commands (``force_N`` is unused: nothing is squeezed).
        tolerance_m: Largest distance of the cable's centre line from the TCP for a grasp.
    """

    def __init__(self, params: GraspParams | None = None, tolerance_m: float = 0.01) -> None:
        super().__init__(params)
        self.tolerance_m = validate.positive("tolerance_m", tolerance_m)
        self._eq: dict[str, int] = {}
        self._cable = None

    def prepare(self, scene: Scene) -> None:
        """Find the arms' grasp equalities; keep the fingers' contacts off the cable."""
        if scene.cable is None:
            raise ParameterError("an equality grasp needs a scene with a cable")
        model = scene.model
        self._eq = {arm: grasp_equality_id(model, arm) for arm in scene.arms}
        self._cable = scene.cable
        self._vertex_bodies = np.array([model.body(n).id for n in scene.cable.vertex_body_names])
        self._hand = {arm: h.hand_bodies[0] for arm, h in scene.arms.items()}
        self._flange = {arm: h.flange_body for arm, h in scene.arms.items()}
        self._width_m = 2.0 * scene.cable.params.radius_m
        self._tip_m = {arm: fingertip_depth_m(scene, arm) for arm in scene.arms}
        # Contact bits: the fingers collide only through FINGER_CONTACT_BIT, which every geom
        # but the cable accepts (MuJoCo fixes a flex's own bits at compile time).
        fingers = {b for arm in scene.arms.values() for b in arm.hand_bodies[1:]}
        is_finger = np.isin(model.geom_bodyid, list(fingers)) & (model.geom_contype > 0)
        model.geom_conaffinity[(~is_finger) & (model.geom_contype > 0)] |= FINGER_CONTACT_BIT
        model.geom_contype[is_finger] = FINGER_CONTACT_BIT
        model.geom_conaffinity[is_finger] = FINGER_CONTACT_BIT

    def close(self, cell: Cell, arm: str) -> None:
        """Move the fingers to the cable's width (a plain move: nothing is squeezed)."""
        command = GripperCommand(self._width_m, self.params.close_speed_m_s)
        cell.set_command(arm, ArmCommand(T_board_tcp=cell.state().arm(arm).T_board_target,
                                         gripper=command))

    def open(self, cell: Cell, arm: str) -> None:
        """Drop the equality and open to the release width."""
        cell.data.eq_active[self._eq[arm]] = 0
        command = GripperCommand(self.params.open_width_m, self.params.open_speed_m_s)
        cell.set_command(arm, ArmCommand(T_board_tcp=cell.state().arm(arm).T_board_target,
                                         gripper=command))

    def outcome(self, cell: Cell, arm: str) -> bool | None:
        """None while the fingers close; then attach if the cable lies between them."""
        gripper = cell.state().arm(arm).gripper
        if gripper.width_m > self._width_m + 1e-3 and gripper.setpoint_m > self._width_m:
            return None
        model, data = cell.model, cell.data
        T = cell.state().arm(arm).T_board_tcp
        # The pads' mid-line, from the fingers' ends up (tool z points down, into the grasp).
        heights = np.linspace(-self._tip_m[arm], PAD_LENGTH_M, 10)
        pads = T[:3, 3] - heights[:, None] * T[:3, 2]
        vertices = self._cable.vertex_positions(model, data)
        if point_to_polyline(pads, vertices).min() > self.tolerance_m:
            return False
        # Pinned vertices have no body: choose among the movable ones.
        positions = data.xpos[self._vertex_bodies]
        gaps = np.linalg.norm(positions[:, None, :] - pads[None], axis=2).min(axis=1)
        k = int(np.argmin(gaps))
        body, hand, eq = int(self._vertex_bodies[k]), self._hand[arm], self._eq[arm]
        model.eq_obj2id[eq] = body
        # Anchor 1 in the hand's frame at the vertex's present position, anchor 2 the vertex.
        R_hand = data.xmat[hand].reshape(3, 3)
        model.eq_data[eq, :3] = R_hand.T @ (positions[k] - data.xpos[hand])
        model.eq_data[eq, 3:6] = 0.0
        data.eq_active[eq] = 1
        return True

    def holding(self, cell: Cell, arm: str) -> bool:
        """The arm's equality is active."""
        return bool(cell.data.eq_active[self._eq[arm]])

    def hold_wrench(self, model: mujoco.MjModel, data: mujoco.MjData, arm: str) -> np.ndarray:
        """The equality's force on the hand (at the anchor) moved to the flange, board axes."""
        # Called every tick for both arms: an arm that holds nothing returns at once, and only
        # the equality rows (MuJoCo puts them first, ``data.ne`` of them) are searched.
        if not self._eq or not data.eq_active[self._eq[arm]]:
            return np.zeros(6)
        eq = self._eq[arm]
        rows = np.flatnonzero(data.efc_id[: data.ne] == eq)
        if rows.size != 3:
            return np.zeros(6)
        # The rows are the world components of (anchor 1 - anchor 2): their force acts on body 1
        # (the hand) at anchor 1.
        f = data.efc_force[rows]
        hand = self._hand[arm]
        anchor = data.xpos[hand] + data.xmat[hand].reshape(3, 3) @ model.eq_data[eq, :3]
        lx, ly, lz = anchor - data.xpos[self._flange[arm]]
        fx, fy, fz = f
        # lever x f by hand: np.cross costs ~20 us on 3-vectors.
        return np.array([fx, fy, fz, ly * fz - lz * fy, lz * fx - lx * fz, lx * fy - ly * fx])
