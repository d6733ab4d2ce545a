"""Building a snap-fit clip into a MuJoCo spec (:func:`add_clip`); geometry in :mod:`core.sim.clip`.

The clip's geoms carry near-hard contact parameters (``CLIP_SOLIMP``, ``priority``
``CLIP_PRIORITY``, a solref time constant of the clip's ``contact_timeconst_s``) so that the
light flex cable cannot walk through the lips or the back wall.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from core.errors import ParameterError, SceneError
from core.sim.clip import CLIP_WALL_M, ClipHandle, ClipParams

#: Contact parameters of the clip geoms (they win over the cable's through ``priority``).
CLIP_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
CLIP_PRIORITY = 1
_RGBA_CLIP = (0.15, 0.15, 0.17, 1.0)
_RGBA_JAW = (0.25, 0.45, 0.8, 1.0)
_RGBA_PLATFORM = (0.6, 0.6, 0.62, 1.0)


def add_clip(
    parent: mujoco.MjSpec | mujoco.MjsBody,
    name: str,
    position_board: np.ndarray,
    opening_u: np.ndarray,
    params: ClipParams,
    *,
    board_height: float = 0.0,
) -> ClipHandle:
    """Add a fixture (platform and snap-fit clip) standing on the board.

    Args:
        parent: The spec (its world body) or a static body whose frame is the board frame at
            the world origin; the handle's geometry is in that frame.
        name: Unique clip name, the prefix of its bodies, joints and geoms.
        position_board: Fixture position (x, y) on the board in [m].
        opening_u: Opening direction u in the board plane, (2,); normalised here.
        params: Clip parameters.
        board_height: z of the board's top surface in [m].

    Returns:
        The clip's handle.
    """
    body_parent = parent.worldbody if isinstance(parent, mujoco.MjSpec) else parent
    _check_board_frame(body_parent)
    T = _clip_frame(name, position_board, opening_u, params, board_height)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, T[:3, :3].reshape(-1))
    body = body_parent.add_body(name=f"{name}/clip", pos=T[:3, 3].tolist(), quat=quat.tolist())
    geoms = _add_housing(body, name, params)
    joints, lips = _add_jaws(body, name, params)
    return ClipHandle(
        name=name,
        params=params,
        T_world_clip=T,
        geom_names=tuple(g.name for g in (*geoms, *lips)),
        jaw_joint_names=(joints[0], joints[1]),
    )


def _lip_room_m(p: ClipParams) -> float:
    """Height of the entry above the platform's top: the lower lip's travel room, in [m]."""
    return p.lip_radius_m * 2 + p.jaw_travel_m + p.entry_gap_m / 2


def _clip_frame(name: str, position_board: np.ndarray, opening_u: np.ndarray,
                p: ClipParams, board_height: float) -> np.ndarray:
    """The clip frame (4, 4) in the board frame: x = u, z up, origin at the entry's centre.

    Raises:
        ParameterError: The position or the opening is not a finite (x, y), or u is zero.
    """
    xy = np.asarray(position_board, dtype=float).reshape(-1)
    u2 = np.asarray(opening_u, dtype=float).reshape(-1)
    if xy.shape != (2,) or not np.isfinite(xy).all():
        raise ParameterError(f"clip {name}: position_board must be a finite (x, y), got {xy}")
    if u2.shape != (2,) or not np.isfinite(u2).all() or np.linalg.norm(u2) < 1e-9:
        raise ParameterError(f"clip {name}: opening_u must be a non-zero (ux, uy), got {u2}")
    u = np.array([*u2 / np.linalg.norm(u2), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, :3] = np.stack([u, np.cross(z, u), z], axis=1)
    T[:3, 3] = [xy[0], xy[1], board_height + p.platform_height_m + _lip_room_m(p)]
    return T


def _contact(p: ClipParams) -> dict:
    """The contact attributes of every geom the cable touches (near-hard, see the module)."""
    return {
        "friction": [p.friction, 0.005, 0.0001],
        "solref": [p.contact_timeconst_s, 1.0],
        "solimp": list(CLIP_SOLIMP),
        "priority": CLIP_PRIORITY,
        "condim": 3,
    }


def _add_housing(body: mujoco.MjsBody, name: str, p: ClipParams) -> list:
    """The seat's ceiling and floor, the back wall and the platform under them (all returned)."""
    box = mujoco.mjtGeom.mjGEOM_BOX
    contact = _contact(p)
    half_w = p.width_m / 2
    half_seat = p.seat_height_m / 2
    seat_len = p.depth_m - p.lip_radius_m
    seat_x = -(p.lip_radius_m + p.depth_m) / 2
    geoms = []
    for side, sign in (("ceiling", 1.0), ("floor", -1.0)):
        geoms.append(body.add_geom(
            name=f"{name}/{side}", type=box, rgba=list(_RGBA_CLIP),
            size=[seat_len / 2, half_w, CLIP_WALL_M / 2],
            pos=[seat_x, 0.0, sign * (half_seat + CLIP_WALL_M / 2)], **contact,
        ))
    geoms.append(body.add_geom(
        name=f"{name}/back_wall", type=box, rgba=list(_RGBA_CLIP),
        size=[CLIP_WALL_M / 2, half_w, half_seat + CLIP_WALL_M],
        pos=[-p.depth_m - CLIP_WALL_M / 2, 0.0, 0.0], **contact,
    ))
    # The platform is part of what the cable touches: with the soft default contact a cable
    # pushed in low sank into it and slid under the seat's floor and the back wall.
    geoms.append(body.add_geom(
        name=f"{name}/platform", type=box, rgba=list(_RGBA_PLATFORM),
        size=[p.depth_m / 2 + CLIP_WALL_M, half_w + CLIP_WALL_M, p.platform_height_m / 2],
        pos=[-p.depth_m / 2, 0.0, -_lip_room_m(p) - p.platform_height_m / 2], **contact,
    ))
    return geoms


def _add_jaws(body: mujoco.MjsBody, name: str, p: ClipParams) -> tuple[list[str], list]:
    """The two sprung jaws, each a slide joint carrying a rounded lip: (joint names, lips)."""
    damping = 2.0 * p.jaw_damping_ratio * math.sqrt(p.jaw_stiffness_N_m * p.jaw_mass_kg)
    contact = _contact(p)
    joints, lips = [], []
    for side, sign in (("upper", 1.0), ("lower", -1.0)):
        jaw = body.add_body(
            name=f"{name}/{side}_jaw",
            pos=[0.0, 0.0, sign * (p.entry_gap_m / 2 + p.lip_radius_m)],
        )
        joint = jaw.add_joint(
            name=f"{name}/{side}_jaw", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, sign],
            range=[0.0, 2.0 * p.jaw_travel_m + p.seat_clearance_m], limited=True,
            stiffness=[p.jaw_stiffness_N_m, 0.0, 0.0], damping=[damping, 0.0, 0.0],
            solref_limit=[p.contact_timeconst_s, 1.0], armature=0.0,
        )
        joints.append(joint.name)
        jaw.mass = p.jaw_mass_kg
        jaw.inertia = [1e-8, 1e-8, 1e-8]
        jaw.explicitinertial = True
        # A capsule along the clip's y axis: the rounded lip.
        lips.append(jaw.add_geom(
            name=f"{name}/{side}_lip", type=mujoco.mjtGeom.mjGEOM_CAPSULE, rgba=list(_RGBA_JAW),
            size=[p.lip_radius_m, p.width_m / 2, 0.0],
            quat=[math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0], **contact,
        ))
    return joints, lips


def _check_board_frame(body: mujoco.MjsBody) -> None:
    if body.name == "world":
        return
    at_origin = np.allclose(body.pos, 0.0) and np.allclose(body.quat, [1.0, 0.0, 0.0, 0.0])
    if not at_origin or body.first_joint() is not None:
        raise SceneError(
            f"clips must be added to the world body or a fixed body at the origin, not "
            f"{body.name!r}"
        )

