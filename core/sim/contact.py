"""Contact with the clips: the fine-step policy near clips and the true contact force.

Why a policy: a snap-fit clip holds a light flex cable only with near-hard contacts (solimp
0.99/0.999, solref time constant about two timesteps) integrated at a fine step (the cell's
default 0.5 ms; 0.25 ms before): at 1 ms the cable walks through the lips, and in a clip trial at
a 1 ms fine step the skill pushed the cable into the back wall. The fine step costs four times
the coarse one (2 ms) for the whole model,
so :class:`ContactPhase` uses it only while the cable is within a margin of some clip, and
switches the step and the clips' contact time constant (two steps) together. The trade-off: a
margin too small lets a fast cable reach a lip during a coarse step (at 0.1 m/s it moves 0.1 mm
per 1 ms, far below the 10 mm default), a margin too large spends fine steps where nothing
touches; the exit margin is larger than the entry margin so the phase does not flicker.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from core import validate
from core.errors import ParameterError

if TYPE_CHECKING:  # clip.py imports this module for contact_force_on_flex
    from core.sim.cable import CableHandle
    from core.sim.clip import ClipHandle

#: Points sampled along each cable element when measuring its distance to a clip.
_SAMPLES_PER_ELEMENT = 6


class ContactPhase:
    """Switches the model between a coarse and a fine timestep as the cable nears the clips.

    Args:
        cable: The cable's handle.
        clips: The clips' handles.
        fine_step_s: Step while the cable is near a clip, in [s].
        coarse_step_s: Step otherwise, in [s]; a whole multiple of ``fine_step_s`` so that a
            control tick of the coarse step is a whole number of fine steps.
        enter_m: Distance from the cable's surface to a clip's bounding box below which the fine
            phase starts, in [m].
        exit_m: Distance above which it ends again, in [m] (>= ``enter_m``).
        max_cable_speed_m_s: Bound on how fast any point of the cable moves, in [m/s]. The
            clearance is measured again only once the cable could have crossed the distance
            to the phase's switching margin at this speed, so a cable far from (or deep
            inside) the clips costs no check per step.
    """

    def __init__(
        self,
        cable: CableHandle,
        clips: Sequence[ClipHandle],
        *,
        fine_step_s: float = 2.5e-4,
        coarse_step_s: float = 1e-3,
        enter_m: float = 0.01,
        exit_m: float = 0.02,
        max_cable_speed_m_s: float = 1.0,
    ) -> None:
        self.cable = cable
        self.clips = tuple(clips)
        self.fine_step_s = validate.positive("fine_step_s", fine_step_s)
        self.coarse_step_s = validate.positive("coarse_step_s", coarse_step_s)
        ratio = coarse_step_s / fine_step_s
        if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9:
            raise ParameterError(
                f"coarse_step_s ({coarse_step_s:g} s) must be a whole multiple of fine_step_s "
                f"({fine_step_s:g} s)"
            )
        self.enter_m = validate.non_negative("enter_m", enter_m)
        self.exit_m = validate.non_negative("exit_m", exit_m)
        if exit_m < enter_m:
            raise ParameterError(f"exit_m ({exit_m:g} m) must be >= enter_m ({enter_m:g} m)")
        self.max_cable_speed_m_s = validate.positive("max_cable_speed_m_s", max_cable_speed_m_s)
        self.fine = False
        self._geom_ids: np.ndarray | None = None
        self._next_check_s = -np.inf
        self._last_check_s = np.inf

    @property
    def steps_per_coarse(self) -> int:
        """Fine steps in one coarse step."""
        return round(self.coarse_step_s / self.fine_step_s)

    def clearance_m(self, model: mujoco.MjModel, data: mujoco.MjData) -> float:
        """Smallest distance from the cable's surface to any clip's bounding box, in [m]."""
        vertices = self.cable.vertex_positions(model, data)
        t = np.linspace(0.0, 1.0, _SAMPLES_PER_ELEMENT, endpoint=False)
        samples = (vertices[:-1, None, :] + t[None, :, None] * np.diff(vertices, axis=0)[:, None])
        samples = np.concatenate([samples.reshape(-1, 3), vertices[-1:]])
        best = np.inf
        for clip in self.clips:
            lo, hi = clip.bounds_clip()
            local = clip.to_clip(samples)
            outside = np.maximum(np.maximum(lo - local, local - hi), 0.0)
            best = min(best, float(np.linalg.norm(outside, axis=1).min()))
        return best - self.cable.params.radius_m

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        """Choose the phase for the current state; returns True while the fine phase is on.

        On a change, sets ``model.opt.timestep`` and the clip geoms' solref time constant to
        two steps of the new phase.
        """
        fine = self.fine
        t = data.time
        if not self.clips:
            fine = False
        elif not self._last_check_s <= t < self._next_check_s:  # due, or time went back
            clearance = self.clearance_m(model, data)
            margin = self.exit_m if self.fine else self.enter_m
            fine = clearance < margin
            # The phase cannot change before the cable has moved |clearance - margin|.
            self._last_check_s = t
            self._next_check_s = t + abs(clearance - margin) / self.max_cable_speed_m_s
        if fine != self.fine or model.opt.timestep != self.timestep_s(fine):
            self.fine = fine
            self._apply(model)
        return self.fine

    def timestep_s(self, fine: bool) -> float:
        """The step of the fine (True) or coarse (False) phase, in [s]."""
        return self.fine_step_s if fine else self.coarse_step_s

    def _apply(self, model: mujoco.MjModel) -> None:
        if self._geom_ids is None:
            self._geom_ids = np.concatenate([c.geom_ids(model) for c in self.clips])
        dt = self.timestep_s(self.fine)
        model.opt.timestep = dt
        model.geom_solref[self._geom_ids, 0] = 2.0 * dt


def contact_wrenches_local(
    model: mujoco.MjModel, data: mujoco.MjData, indices: np.ndarray
) -> np.ndarray:
    """The contact-frame wrenches (K, 6) of contacts ``indices``, as ``mj_contactForce`` gives.

    With elliptic cones (the work cell's) the constraint forces are already in the contact
    frame (normal, two tangents, then torsion and rolling up to the contact's ``dim``), so they
    are read in one pass over ``efc_force``; pyramidal cones go through ``mj_contactForce``.
    A contact without constraint rows (``efc_address`` -1) carries no force.
    """
    indices = np.asarray(indices, dtype=int)
    out = np.zeros((indices.size, 6))
    if not indices.size:
        return out
    if model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
        for row, i in enumerate(indices):
            mujoco.mj_contactForce(model, data, int(i), out[row])
        return out
    adr = data.contact.efc_address[indices]
    dim = data.contact.dim[indices]
    for k in range(6):
        has = (dim > k) & (adr >= 0)
        if not has.any():
            break
        out[has, k] = data.efc_force[adr[has] + k]
    return out


def contact_force_on_flex(
    model: mujoco.MjModel, data: mujoco.MjData, flex_id: int, geom_ids: np.ndarray
) -> np.ndarray:
    """Sum of the contact forces that the geoms ``geom_ids`` exert on flex ``flex_id``, world [N].

    MuJoCo's force/torque site sensor does not see flex contacts; this reads the contacts.
    """
    if not data.ncon:
        return np.zeros(3)
    con = data.contact
    flex, geom = con.flex[: data.ncon], con.geom[: data.ncon]  # (ncon, 2) each
    # A lookup table instead of np.isin (a sort per call): one more slot for geom -1, the flex
    # side of a contact, which is never one of the geoms.
    chosen = np.zeros(model.ngeom + 1, dtype=bool)
    chosen[np.asarray(geom_ids, dtype=int)] = True
    chosen[-1] = False
    cable_first = (flex[:, 0] == flex_id) & chosen[geom[:, 1]]
    cable_second = (flex[:, 1] == flex_id) & chosen[geom[:, 0]] & ~cable_first
    hits = np.flatnonzero(cable_first | cable_second)
    if not hits.size:
        return np.zeros(3)
    local = contact_wrenches_local(model, data, hits)[:, :3]
    # contact.frame rows are the contact axes in the world frame (normal first, pointing
    # from object 1 to object 2); the force pushes object 2 along it, object 1 against it.
    frames = con.frame[hits].reshape(-1, 3, 3)
    force = np.einsum("kij,ki->kj", frames, local)  # frame^T @ local per contact
    sign = np.where(cable_first[hits], -1.0, 1.0)
    return (sign[:, None] * force).sum(axis=0)
