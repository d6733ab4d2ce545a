"""A bare clip with a short cable held by two mocap "hands": the clip's test and probe rig.

No arms: each hand is a mocap body holding two adjacent cable vertices through ``connect``
equalities (a clamp, like a gripper; mocap pins would need zero rod damping). Moving the hands
along -u pushes the cable into the clip by motion alone, as the paper's motion-control baseline.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from core.sim.cable import CableHandle, CableParams, add_cable, configure_cable_options
from core.sim.clip import ClipHandle, ClipParams
from core.sim.clip_build import add_clip

#: Hands hold the cable this far either side of the clip, in [m].
HAND_OFFSET_M = 0.1
_HAND_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)


@dataclass(frozen=True, eq=False)
class ClipRig:
    """A compiled bare-clip rig.

    Attributes:
        model: The compiled model.
        data: Its simulation state.
        cable: The cable's handle.
        clip: The clip's handle (at the board origin, opening +x).
        hand_mocap: Mocap indices of the two hands, (2,).
        hand_home_world: Hand positions at build time, (2, 3) [m].
        hand_equalities: Ids of the hands' connect equalities.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    cable: CableHandle
    clip: ClipHandle
    hand_mocap: np.ndarray
    hand_home_world: np.ndarray
    hand_equalities: np.ndarray

    def move_hands(self, offset_world: np.ndarray) -> None:
        """Put both hands at their home position plus ``offset_world`` (3,) [m]."""
        self.data.mocap_pos[self.hand_mocap] = self.hand_home_world + offset_world

    def release(self) -> None:
        """Open both hands: deactivate their equalities (the cable's own stay active)."""
        self.data.eq_active[self.hand_equalities] = 0

    def force_u_N(self) -> float:
        """Contact force of the clip on the cable along u (positive pushes it out), [N]."""
        f = self.clip.contact_force_world(self.model, self.data, self.cable.flex_id(self.model))
        return float(f @ self.clip.opening_world)

    def state(self) -> str:
        """The clip's state for the current cable."""
        vertices = self.cable.vertex_positions(self.model, self.data)
        return self.clip.state(self.model, self.data, vertices)

    def centre_clip(self) -> np.ndarray:
        """Where the cable's centre line crosses the clip's middle plane, clip frame, (3,) [m]."""
        local = self.clip.to_clip(self.cable.vertex_positions(self.model, self.data))
        y = local[:, 1]
        i = int(np.flatnonzero((y[:-1] <= 0.0) != (y[1:] <= 0.0))[0])
        w = y[i] / (y[i] - y[i + 1])
        return local[i] + w * (local[i + 1] - local[i])


def build_clip_rig(
    cable: CableParams, clip: ClipParams, *, timestep_s: float = 2.5e-4, standoff_m: float = 0.002
) -> ClipRig:
    """A clip at the origin opening +x, and a straight cable along y in front of its mouth.

    Args:
        cable: Cable parameters (a short piece, e.g. 0.3 m with 12 segments, keeps it fast).
        clip: Clip parameters.
        timestep_s: Simulation step in [s] (the clip needs the fine step, see core.sim.contact).
        standoff_m: Gap between the cable's surface and the lips at the start, in [m].

    Returns:
        The compiled rig with the cable placed.
    """
    spec = mujoco.MjSpec()
    configure_cable_options(spec, timestep_s)
    handle = add_clip(spec, "clip", np.zeros(2), np.array([1.0, 0.0]), clip)
    entry = handle.entry_world
    x0 = entry[0] + clip.lip_radius_m + cable.radius_m + standoff_m
    y = np.linspace(-cable.length_m / 2, cable.length_m / 2, cable.n_segments + 1)
    points = np.stack([np.full_like(y, x0), y, np.full_like(y, entry[2])], axis=1)
    cable_handle = add_cable(spec, cable, points)
    names = []
    for side, sign in (("left", -1.0), ("right", 1.0)):
        nearest = int(np.argmin(np.abs(y - sign * HAND_OFFSET_M)))
        held = (nearest, nearest + 1) if sign < 0 else (nearest - 1, nearest)
        hand = spec.worldbody.add_body(
            name=f"hand_{side}", pos=points[list(held)].mean(axis=0).tolist(), mocap=True
        )
        names.append(hand.name)
        for vertex in held:
            spec.add_equality(
                type=mujoco.mjtEq.mjEQ_CONNECT, name=f"hand_{side}_{vertex}",
                name1=f"{cable_handle.flex_name}_{vertex}", name2=hand.name,
                objtype=mujoco.mjtObj.mjOBJ_BODY, solref=[2.0 * timestep_s, 1.0],
                solimp=list(_HAND_SOLIMP),
            )
    model = spec.compile()
    data = mujoco.MjData(model)
    cable_handle.place(model, data)
    mocap = np.array([model.body(n).mocapid[0] for n in names])
    equalities = np.array(
        [i for i in range(model.neq) if model.eq(i).name.startswith("hand_")], dtype=int
    )
    return ClipRig(
        model=model, data=data, cable=cable_handle, clip=handle, hand_mocap=mocap,
        hand_home_world=data.mocap_pos[mocap].copy(), hand_equalities=equalities,
    )
