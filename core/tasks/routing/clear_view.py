"""A clear view (an addition beyond the paper): an arm that hides the cable swings its elbow aside.

The overhead camera sees the cable past the arms. An arm holding the head low over the board
often hides most of the cable under its forearm and wrist, and the look fails (no cable in
view); the last estimate carried forward is then all the router has, and after a slip or a
clip Error it is stale. The Panda is redundant: the same TCP pose has a one-parameter family of
elbow postures, and some put the forearm out of the camera's line of sight. So when a look
outside a skill fails, the arm that hides the most of the estimated cable (rays from the
camera to the points of the carried S_t, against the arms' visual meshes placed by their own
joints: the robot's kinematics and the camera's calibration, no simulator state of the cable)
takes the IK solution at its present TCP pose that hides the fewest, swings its nullspace
there with the TCP held, and the camera looks again; then the arm swings back to the posture
it had, which earlier steps chose for the other arm's room (:func:`tracking.leader_posture`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from core.control.robot_model import ARM_DOF
from core.sim.scene import ARM_NAMES, CAMERA

if TYPE_CHECKING:
    from core.tasks.routing.router import Router

#: The arms' visual meshes are in this geom group (the collision geoms and the cable are not).
ARM_VISUAL_GROUP = 1
#: A ray that meets an arm's mesh this much before the estimated point counts as hidden, [m].
HIDDEN_MARGIN_M = 0.005
#: The fewest hidden points worth a swing: fewer, and the arm did not cause the failed look.
MIN_HIDDEN_POINTS = 5
#: IK solutions of the present TCP pose scored for the view.
CANDIDATE_POSTURES = 8
#: A posture must uncover at least this share of the points the arm hides now.
MIN_UNCOVERED_SHARE = 0.5
#: Joint speed of the swing's posture blend, in [rad/s], and its shortest time, in [s].
SWING_SPEED_RAD_S = 0.6
MIN_SWING_S = 0.8
#: Time the elbow is given to settle on its new posture before the look, in [s].
SWING_SETTLE_S = 0.5
#: Postures along the blend checked for collisions.
SWING_CHECKS = 6


class ViewProbe:
    """Counts the points an arm hides from the camera, with the arms at given joints.

    A private ``MjData`` takes the cell's joints, the probed arm's seven set to the candidate;
    ``mj_kinematics`` places the meshes and ``mj_ray`` casts only against the arms' visual group.

    Args:
        model: The cell's model.
        arm_bodies: Each arm's body ids (its links and hand).
    """

    def __init__(self, model: mujoco.MjModel, arm_bodies: dict[str, frozenset[int]]) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.arm_bodies = arm_bodies
        self._group = np.zeros(6, dtype=np.uint8)
        self._group[ARM_VISUAL_GROUP] = 1
        self._geom = np.zeros(1, dtype=np.int32)

    @classmethod
    def for_router(cls, router: Router) -> ViewProbe:
        """The probe of ``router``'s cell (arm bodies by their name prefix)."""
        model = router.cell.model
        names = {i: model.body(i).name for i in range(model.nbody)}
        bodies = {a: frozenset(i for i, n in names.items() if n.startswith(f"{a}/"))
                  for a in ARM_NAMES}
        return cls(model, bodies)

    def hidden(self, qpos: np.ndarray, camera_m: np.ndarray,
               points: np.ndarray) -> dict[str, int]:
        """Per arm, how many of ``points`` (N, 3) [m] its meshes hide from ``camera_m`` (3,).

        ``qpos`` (nq,) places the arms (the cable's entries are not read by the rays).
        """
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        counts = dict.fromkeys(self.arm_bodies, 0)
        origin = np.asarray(camera_m, dtype=float)
        for point in np.asarray(points, dtype=float):
            ray = point - origin
            distance = float(np.linalg.norm(ray))
            if distance <= 0.0:
                continue
            hit = mujoco.mj_ray(self.model, self.data, origin, ray / distance, self._group,
                                0, -1, self._geom)
            if hit < 0.0 or hit > distance - HIDDEN_MARGIN_M:
                continue
            body = int(self.model.geom_bodyid[self._geom[0]])
            for arm, ids in self.arm_bodies.items():
                if body in ids:
                    counts[arm] += 1
        return counts


def look_clear(router: Router) -> np.ndarray:
    """S_t (N, 3) [m] from a look; if it failed, again with the hiding arm's elbow aside.

    Only between skills (the arms hold still): the entry levelling and the seat looks inside
    the clip-fixing skill call :meth:`Router.look` directly.
    """
    shape, failure = router.look()
    if failure is None or not router.params.features.clear_view:
        return shape
    cell = router.cell
    camera_m = cell.data.cam_xpos[cell.model.camera(CAMERA).id].copy()
    hidden = router.view_probe().hidden(cell.data.qpos, camera_m, shape)
    arm = max(hidden, key=hidden.get)
    if hidden[arm] < MIN_HIDDEN_POINTS:
        return shape
    q_clear = clear_posture(router, arm, camera_m, shape, hidden_now=hidden[arm])
    if q_clear is None:
        router.event("perception_carried", f"the {arm} arm hides {hidden[arm]} points of "
                                           "S_t and no posture of its TCP pose shows them")
        return shape
    q_before = cell.state().arm(arm).q.copy()
    posture_before = cell.posture(arm)
    swing(router, arm, q_clear)
    again, failure = router.look()
    router.event("view_cleared", f"the {arm} arm swung its elbow aside (it hid "
                                 f"{hidden[arm]} points of S_t); the look again "
                                 + ("failed" if failure is not None else "saw the cable"))
    swing(router, arm, q_before)
    cell.set_posture(arm, posture_before)
    return again


def clear_posture(router: Router, arm: str, camera_m: np.ndarray, shape: np.ndarray, *,
                  hidden_now: int) -> np.ndarray | None:
    """The joints (7,) [rad] of ``arm``'s TCP pose that hide the fewest points, or None.

    A candidate must be free of collisions (with the swing's blend from the present joints)
    and uncover at least ``MIN_UNCOVERED_SHARE`` of the ``hidden_now`` points.
    """
    cell, planner, probe = router.cell, router.planner, router.view_probe()
    q_now = cell.state().arm(arm).q.copy()
    T_now = cell.state().arm(arm).T_board_tcp
    adr = np.asarray(router.scene.arms[arm].qpos_adr[:ARM_DOF])
    qpos = cell.data.qpos.copy()
    best, best_hidden = None, hidden_now * (1.0 - MIN_UNCOVERED_SHARE)
    for candidate in planner.ik[arm].solutions(T_now, q_ref=q_now,
                                              max_solutions=CANDIDATE_POSTURES):
        qpos[adr] = candidate.q
        count = probe.hidden(qpos, camera_m, shape)[arm]
        if count <= best_hidden and swing_is_free(router, arm, q_now, candidate.q):
            best, best_hidden = candidate.q.copy(), count
    return best


def swing_is_free(router: Router, arm: str, q_from: np.ndarray, q_to: np.ndarray) -> bool:
    """Whether the blend from ``q_from`` to ``q_to`` (7,) [rad] keeps clear of everything."""
    checker = router.planner.checker(arm)
    return all(checker.is_free(q_from + s * (q_to - q_from))
               for s in np.linspace(0.0, 1.0, SWING_CHECKS)[1:])


def swing(router: Router, arm: str, q_to: np.ndarray) -> None:
    """Pull ``arm``'s nullspace from its joints now to ``q_to`` (7,) [rad], the TCP held."""
    cell, motion = router.cell, router.motion
    q_from = cell.state().arm(arm).q.copy()
    motion.command(arm, cell.target(arm))  # the TCP held where it is commanded, no twist
    duration_s = max(MIN_SWING_S, float(np.max(np.abs(q_to - q_from))) / SWING_SPEED_RAD_S)
    ticks = max(1, round(duration_s / motion.dt_s))
    for k in range(1, ticks + 1):
        cell.set_posture(arm, q_from + (k / ticks) * (q_to - q_from))
        motion.step()
    motion.idle(SWING_SETTLE_S)
