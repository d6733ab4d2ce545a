"""Near-hard finger contacts, so the Panda's fingers can hold a flex cable by contact.

Both the fingers' contacts and the joint equality that makes the second finger mimic the driven
one are soft by default: the contact stiffness scales with the tiny vertex mass, so the fingers
close straight through a flex cable, and the coupling yields under the grasp force, so the pair
slides sideways and shoves the cable off centre. Every cell whose grippers hold the cable by
contact (the clip experiment, the routing cell's finger grasp) hardens them first.
"""

from __future__ import annotations

import mujoco
import numpy as np

from core.panda_asset import FINGER_JOINTS
from core.sim.scene import Scene

#: Contact parameters of the finger pads (they win over the cable's through ``priority``).
FINGER_PRIORITY = 2
FINGER_SOLREF = (0.002, 1.0)
FINGER_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)


def harden_grippers(scene: Scene) -> np.ndarray:
    """Make the fingers' contacts and their mimic coupling near-hard; returns the finger geoms.

    Both are soft by default: the contacts let the fingers close through a flex cable (see the
    module docstring), and the joint equality that makes the second finger mimic the driven one
    yields under the grasp force, so the pair slides sideways and shoves the cable off centre.
    """
    model = scene.model
    fingers = {b for arm in scene.arms.values() for b in arm.hand_bodies[1:]}
    ids = np.array([
        g for g in range(model.ngeom)
        if model.geom_bodyid[g] in fingers and model.geom_contype[g]
    ], dtype=int)
    model.geom_priority[ids] = FINGER_PRIORITY
    model.geom_solref[ids] = FINGER_SOLREF
    model.geom_solimp[ids] = FINGER_SOLIMP
    finger_joints = {
        model.joint(f"{arm}/{joint}").id for arm in scene.arms for joint in FINGER_JOINTS
    }
    couplings = [
        i for i in range(model.neq)
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT and model.eq_obj1id[i] in finger_joints
    ]
    model.eq_solref[couplings] = FINGER_SOLREF
    model.eq_solimp[couplings] = FINGER_SOLIMP
    return ids
