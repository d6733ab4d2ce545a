"""The work cell as the task planner runs it: hold force in the true wrench, fine step on demand.

Three differences from :class:`core.sim.cell.Cell`:

- the "true" wrench of each arm adds what the grasp model's hold puts on the hand
  (:meth:`core.tasks.grasp.GraspModel.hold_wrench`): with an equality grasp the cable's pull
  reaches the hand through the equality, not through contacts, and the comparison of the
  estimated with the true wrench would otherwise be dishonest;
- the fine physics step is used only near the clip being fixed (:meth:`RoutingCell.fine_near`),
  not near every clip. In a routing cell the cable always lies in the assistive fixture and,
  later, in every clip already fixed, so the base cell's policy would run the whole route at
  the fine step. A seated cable holds at the coarse step with the coarse contact time constant
  (tests/test_routing_sim.py checks it); only pushing it past the lips needs the fine one;
- the elbow's posture can be set (:meth:`RoutingCell.set_posture`), so that an arm follows a
  planned joint path, not only its TCP poses.
"""

from __future__ import annotations

import numpy as np

from core.control.robot_model import ARM_DOF
from core.errors import ParameterError
from core.sim.cell import Cell, CellConfig
from core.sim.contact import ContactPhase
from core.sim.scene import ArmHandle, Scene
from core.tasks.grasp import GraspModel


class RoutingCell(Cell):
    """A :class:`Cell` with the grasp model's hold wrench and a per-clip fine-step policy.

    Args:
        scene: The compiled routing scene.
        config: Rates, gains and sensing options.
        grasp: The grasp model whose hold force enters the true wrench.
    """

    def __init__(self, scene: Scene, config: CellConfig, grasp: GraspModel) -> None:
        self.grasp = grasp  # before the base class senses for the first time
        super().__init__(scene, config)
        self.fine_near(None)

    def fine_near(self, clip_indices: tuple[int, ...] | None) -> None:
        """Use the fine step only while the cable is near one of these clips (None: never).

        ``clip_indices`` index the scene's clips. Without clips the model runs at the coarse
        step, with the clips' contact time constant set to two coarse steps.
        """
        cable = self.scene.cable
        if cable is None or not self.scene.clips:
            return
        c = self.config
        self.model.opt.timestep = c.physics_dt_s
        for clip in self.scene.clips:
            self.model.geom_solref[clip.geom_ids(self.model), 0] = 2.0 * c.physics_dt_s
        self.set_contact_phase(None if not clip_indices else ContactPhase(
            cable, tuple(self.scene.clips[i] for i in clip_indices), fine_step_s=c.fine_dt_s,
            coarse_step_s=c.physics_dt_s, enter_m=c.clip_zone_m, exit_m=c.clip_zone_m + 0.01))

    def set_posture(self, arm: str, q: np.ndarray) -> None:
        """Pull ``arm``'s nullspace (its elbow) toward the joints ``q`` (7,) [rad].

        The Cartesian impedance leaves the redundant elbow to its posture term, which pulls
        toward the home posture: on a planned joint path the TCP followed, but the elbow swung
        off the path into the other arm (measured). The router sets the posture along the path.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (ARM_DOF,) or not np.all(np.isfinite(q)):
            raise ParameterError(f"a posture must be 7 finite joint angles, got {q!r}")
        self._arms[arm].impedance.q_posture = q.copy()

    def hold_wrench(self, h: ArmHandle) -> np.ndarray:
        """The grasp model's hold force on the hand (the base cell adds it to the contacts)."""
        return self.grasp.hold_wrench(self.model, self.data, h.name)
