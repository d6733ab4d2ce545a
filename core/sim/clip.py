"""A snap-fit cable clip on a fixture platform, with spring-loaded jaws.

The clip frame: origin at the entry point (the middle of the mouth between the two lips, at the
height of a seated cable's axis), x along the opening direction u (out of the clip), z up, and
y = z x u along the cable when it is seated. The cable enters moving along -u.

Geometry (all edges the cable can touch are rounded):

- two jaws, an upper and a lower lip, each a capsule along y on its own slide joint along z,
  preloaded against a stop so that the mouth rests at ``entry_gap_m`` (narrower than the cable)
  and opens against a spring of ``jaw_stiffness_N_m``;
- behind the lips a seat, a slot a little taller than the cable, closed by a back wall
  ``depth_m`` behind the entry;
- below it a platform of height ``platform_height_m`` (the paper's z_f) standing on the board.

Contacts between the cable and the clip only hold with near-hard contact parameters: default
soft contacts let the light flex vertices walk through the lips and even the back wall. The clip
geoms therefore carry ``priority`` 1 with solimp (0.99, 0.999) and a solref time constant of two
fine timesteps (see :mod:`core.sim.contact`). This module holds the clip's parameters and its
handle (state, seat tests); :mod:`core.sim.clip_build` adds one to a MuJoCo spec.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from core import validate
from core.errors import ParameterError
from core.shape.curve import plane_crossings
from core.sim.contact import contact_force_on_flex

ClipState = Literal["empty", "seated"]
CLIP_STATES: tuple[str, ...] = ("empty", "seated")

#: Thickness of the seat's plates and of the back wall, in [m].
CLIP_WALL_M = 0.002


@dataclass(frozen=True)
class ClipParams:
    """Geometry and compliance of a snap-fit clip, in SI units; defaults: the paper's 2 cm clip.

    Attributes:
        depth_m: Distance from the entry (lip line) back to the back wall along -u, in [m].
        entry_gap_m: Rest gap between the two lips in [m]; narrower than the cable.
        jaw_stiffness_N_m: Spring stiffness of each jaw in [N/m].
        retention_N: Rated pull-out force in [N]: the clip holds a seated cable against pulls
            along +u below it. It must not exceed :attr:`snap_force_N`, what the jaws deliver.
        platform_height_m: Height z_f of the platform under the clip, in [m].
        friction: Sliding friction coefficient between cable and clip.
        cable_diameter_m: Diameter of the cable the clip is made for, in [m].
        width_m: Extent of the clip along the cable, in [m].
        lip_radius_m: Radius of the rounded lips in [m].
        seat_clearance_m: How much taller the seat slot is than the cable, in [m].
        jaw_mass_kg: Moving mass of each jaw in [kg].
        jaw_damping_ratio: Damping ratio of each jaw's spring-mass system.
        contact_timeconst_s: solref time constant of cable-clip contacts in [s]; about two fine
            timesteps (MuJoCo stiffens it to what a coarser step resolves).
    """

    depth_m: float = 0.02
    entry_gap_m: float = 0.003
    jaw_stiffness_N_m: float = 25_000.0
    retention_N: float = 5.0
    platform_height_m: float = 0.02
    friction: float = 0.3
    cable_diameter_m: float = 0.004
    width_m: float = 0.012
    lip_radius_m: float = 0.0015
    seat_clearance_m: float = 0.0005
    jaw_mass_kg: float = 0.002
    jaw_damping_ratio: float = 0.5
    contact_timeconst_s: float = 5e-4

    def __post_init__(self) -> None:
        for name in (
            "depth_m", "entry_gap_m", "jaw_stiffness_N_m", "retention_N", "platform_height_m",
            "cable_diameter_m", "width_m", "lip_radius_m", "seat_clearance_m", "jaw_mass_kg",
            "contact_timeconst_s",
        ):
            validate.positive(name, getattr(self, name))
        validate.non_negative("friction", self.friction)
        validate.non_negative("jaw_damping_ratio", self.jaw_damping_ratio)
        if self.entry_gap_m >= self.cable_diameter_m:
            raise ParameterError(
                f"entry_gap_m ({self.entry_gap_m:g} m) must be narrower than the cable diameter "
                f"({self.cable_diameter_m:g} m), or the clip cannot snap"
            )
        shallowest = self.lip_radius_m + self.cable_diameter_m + 0.001
        if self.depth_m < shallowest:
            raise ParameterError(
                f"depth_m ({self.depth_m:g} m) leaves no seat behind the lips; "
                f"need >= {shallowest:g} m"
            )
        if self.retention_N > self.snap_force_N:
            raise ParameterError(
                f"retention_N ({self.retention_N:g} N) exceeds the {self.snap_force_N:.3g} N "
                f"the jaws resist with jaw_stiffness_N_m={self.jaw_stiffness_N_m:g}; raise the "
                f"stiffness or lower the retention"
            )

    @property
    def cable_radius_m(self) -> float:
        """Radius of the cable the clip is made for, in [m]."""
        return self.cable_diameter_m / 2.0

    @property
    def jaw_travel_m(self) -> float:
        """How far each jaw opens for the cable to pass, (diameter - gap) / 2, in [m]."""
        return (self.cable_diameter_m - self.entry_gap_m) / 2.0

    @property
    def snap_force_N(self) -> float:
        """Quasi-static peak force along u to push the cable past both lips (or pull it out).

        A cylinder of the cable's radius slides over two rounded lips on springs; with the
        contact normal at angle phi to the push, each jaw resists k d (mu + tan phi) /
        (1 - mu tan phi) at opening d. The peak over the passage is returned, in [N].
        """
        return float(self._passage_force_N(np.linspace(0.0, self.jaw_travel_m, 400)).max())

    @property
    def seat_height_m(self) -> float:
        """Inner height of the seat slot in [m]."""
        return self.cable_diameter_m + self.seat_clearance_m

    @property
    def snug_depth_m(self) -> float:
        """How far behind the lip line a snugly seated cable's axis rests, in [m].

        The lip's radius plus the cable's: the shallowest a seated cable lies.
        """
        return self.lip_radius_m + self.cable_radius_m

    @property
    def slot_half_height_m(self) -> float:
        """Largest height of a seated cable's axis from the seat's middle, in [m].

        Half the slot's inner height, plus half the cable's radius for a measured axis.
        """
        return self.seat_height_m / 2 + self.cable_radius_m / 2

    @property
    def hold_depth_m(self) -> float:
        """Where a fixture holds the cable: its axis's depth behind the entry along -u, in [m].

        A seated cable is free between just behind the lips (:attr:`snug_depth_m`)
        and against the back wall (``depth_m - cable_radius_m``); which one depends on the pull
        of the cable beside the clip. This is the middle of that travel, where the layout's
        fixture point goes, so the cable lies within half the travel of the desired shape.
        """
        return (self.lip_radius_m + self.depth_m) / 2.0

    @property
    def outer_half_width_m(self) -> float:
        """Half the clip's outer extent along the cable (its plates and platform), in [m]."""
        return self.width_m / 2.0 + CLIP_WALL_M

    @property
    def lip_clear_m(self) -> float:
        """Distance behind the lip line at which a centred cable clears the resting lips, [m]."""
        reach = self.cable_radius_m + self.lip_radius_m
        return math.sqrt(reach**2 - (self.entry_gap_m / 2 + self.lip_radius_m) ** 2)

    def _passage_force_N(self, opening_m: np.ndarray) -> np.ndarray:
        reach = self.cable_radius_m + self.lip_radius_m
        lever = self.entry_gap_m / 2 + self.lip_radius_m + opening_m  # lip centre height
        along = np.sqrt(np.maximum(reach**2 - lever**2, 0.0))  # cable centre before the lips
        mu = self.friction
        denominator = lever - mu * along
        with np.errstate(divide="ignore", invalid="ignore"):
            per_jaw = self.jaw_stiffness_N_m * opening_m * (mu * lever + along) / denominator
        return np.where(denominator > 0.0, 2.0 * per_jaw, np.inf)


@dataclass(frozen=True, eq=False)
class ClipHandle:
    """A clip added to a spec: its names and its geometry in the world (= board) frame.

    Attributes:
        name: Clip name; its bodies and geoms are named ``<name>/...``.
        params: The clip's parameters.
        T_world_clip: Pose of the clip frame (see the module docstring), (4, 4).
        geom_names: Every clip geom the cable can touch (seat, wall, platform, lips).
        jaw_joint_names: The upper and lower jaws' slide joints.
    """

    name: str
    params: ClipParams
    T_world_clip: np.ndarray
    geom_names: tuple[str, ...]
    jaw_joint_names: tuple[str, str]

    @property
    def entry_world(self) -> np.ndarray:
        """The middle of the mouth between the lips, at seated-cable axis height, (3,) [m]."""
        return self.T_world_clip[:3, 3].copy()

    @property
    def opening_world(self) -> np.ndarray:
        """Unit opening direction u (out of the clip), (3,)."""
        return self.T_world_clip[:3, 0].copy()

    @property
    def axis_world(self) -> np.ndarray:
        """Unit direction of a seated cable, (3,)."""
        return self.T_world_clip[:3, 1].copy()

    @property
    def seat_world(self) -> np.ndarray:
        """Where a snugly seated cable's axis lies: just behind the lips, (3,) [m]."""
        return self.entry_world - self.params.snug_depth_m * self.opening_world

    @property
    def hold_world(self) -> np.ndarray:
        """The fixture's point: the middle of a seated cable's travel in the seat, (3,) [m]."""
        return self.entry_world - self.params.hold_depth_m * self.opening_world

    @property
    def back_wall_world(self) -> np.ndarray:
        """The middle of the back wall's inner face, (3,) [m]."""
        return self.entry_world - self.params.depth_m * self.opening_world

    def bounds_clip(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lower, upper) of the clip without its platform, clip frame [m]."""
        p = self.params
        half_z = p.seat_height_m / 2 + p.jaw_travel_m + 2 * p.lip_radius_m
        lower = np.array([-p.depth_m - CLIP_WALL_M, -p.width_m / 2, -half_z])
        upper = np.array([p.lip_radius_m, p.width_m / 2, half_z])
        return lower, upper

    def to_clip(self, points_world: np.ndarray) -> np.ndarray:
        """World points (N, 3) [m] expressed in the clip frame, (N, 3) [m]."""
        R, p = self.T_world_clip[:3, :3], self.T_world_clip[:3, 3]
        return (np.asarray(points_world, dtype=float) - p) @ R

    def state(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        cable_vertices: np.ndarray,
        *,
        behind_m: float = 0.0,
    ) -> ClipState:
        """``"seated"`` if the cable's centre line crosses the clip's middle plane inside the seat.

        The seat is the slot behind the lips' ridge (the lip line, where the jaws open widest, so
        that the lips push a cable behind it inwards) and in front of the back wall. ``model`` and
        ``data`` keep the (model, data) convention of every sensor; the state depends only on the
        vertices.

        Args:
            model: The compiled model (unused).
            data: The simulation state (unused).
            cable_vertices: Cable centre line in the world frame, (V, 3) [m].
            behind_m: How far behind the lip line the crossing must lie, in [m]: a margin for
                a centre line that is measured (a seated cable rests at least
                :attr:`ClipParams.snug_depth_m` behind it), 0 for the simulator's.
        """
        del model, data
        return "seated" if self.centreline_in_seat(cable_vertices, behind_m=behind_m) else "empty"

    def centreline_in_seat(self, centreline: np.ndarray, *, behind_m: float = 0.0) -> bool:
        """Whether a centre line (V, 3) [m], world frame, crosses the middle plane in the seat.

        Pure geometry of the clip's planned pose: it reads no simulation state, so a router may
        apply it to the perceived S_t (:meth:`state` applies it to the simulator's cable).
        """
        p = self.params
        validate.non_negative("behind_m", behind_m)
        for x, _, z in plane_crossings(self.to_clip(centreline), axis=1):
            behind_lips = -p.depth_m < x < -behind_m
            in_slot = abs(z) < p.slot_half_height_m
            if behind_lips and in_slot:
                return True
        return False

    def geom_ids(self, model: mujoco.MjModel) -> np.ndarray:
        """Ids of :attr:`geom_names` in ``model``."""
        return np.array([model.geom(n).id for n in self.geom_names])

    def contact_force_world(
        self, model: mujoco.MjModel, data: mujoco.MjData, flex_id: int
    ) -> np.ndarray:
        """Total contact force the clip exerts on flex ``flex_id`` (the cable), world frame, [N]."""
        return contact_force_on_flex(model, data, flex_id, self.geom_ids(model))

    def jaw_openings_m(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """How far the upper and lower jaws are open, (2,) [m]."""
        return np.array([data.joint(n).qpos[0] for n in self.jaw_joint_names])


def entry_for_hold(hold_xy: np.ndarray, opening_u: np.ndarray, params: ClipParams) -> np.ndarray:
    """Board-plane entry (x, y) of a clip that holds the cable at ``hold_xy``, in [m].

    A layout's fixture position is where the cable should lie; the clip's mouth stands
    :attr:`ClipParams.hold_depth_m` out from it along the opening direction ``opening_u``.
    """
    xy = np.asarray(hold_xy, dtype=float).reshape(-1)
    u = np.asarray(opening_u, dtype=float).reshape(-1)
    if xy.shape != (2,) or u.shape != (2,) or not np.isfinite([*xy, *u]).all():
        raise ParameterError(f"hold_xy and opening_u must be finite (x, y), got {xy}, {u}")
    norm = float(np.linalg.norm(u))
    if norm < 1e-9:
        raise ParameterError(f"opening_u must be non-zero, got {u}")
    return xy + params.hold_depth_m * u / norm
