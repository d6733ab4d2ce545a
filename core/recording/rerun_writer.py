"""Write a recorded run as a Rerun ``.rrd`` file (the optional extra ``clipwright[rerun]``).

What the Rerun viewer shows, on the ``sim_time`` timeline:

- ``<arm>`` (``leader``, ``follower``): both Pandas from the same URDF the simulator uses
  (Rerun's own URDF loader, one frame prefix per arm); ``arms/<arm>/base`` places each at its
  base and ``arms/<arm>/joints`` poses it, through the named frames ``<arm>/panda_link*``;
- ``cable``: the cable's centre line as a line strip; ``board`` and ``clips`` as boxes
  (seated clips green) when the recording has the cell's context; ``shape`` the desired S*;
- ``plots/<arm>/wrench/*`` and ``plots/<arm>/wrench_true/*``: the estimated and true wrenches,
  ``plots/<arm>/stiffness/*`` the applied K_c(t), ``plots/status/T`` and ``plots/status/C`` the
  DLO status' tension proxy (|f| at the follower) and contact (|f| at the leader), as scalars;
- ``log/node``: the skill node each time it changes, and ``log/events`` the run's events, as
  text logs.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from core import panda_asset
from core.errors import ClipwrightError
from core.recording.run_recording import RunRecording
from core.sim.scene import BoardParams

ARMS = ("leader", "follower")
AXES = ("x", "y", "z", "rx", "ry", "rz")
SEATED_RGB = (40, 170, 60)
EMPTY_RGB = (200, 200, 200)


def _rerun():  # noqa: ANN202  (returns the rerun module, imported only here)
    try:
        import rerun  # noqa: PLC0415
        from rerun.urdf import UrdfTree  # noqa: F401, PLC0415
    except ImportError:
        raise ClipwrightError("writing a Rerun file needs the optional extra: "
                              "pip install 'clipwright[rerun]' (rerun-sdk)") from None
    return rerun


def write_rrd(recording: RunRecording, path: str | os.PathLike) -> Path:
    """Write ``recording`` to the ``.rrd`` file ``path``; returns the path.

    Raises:
        ClipwrightError: The ``rerun`` extra is not installed (the message names it).
    """
    rr = _rerun()
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("clipwright", recording_id=f"clipwright-{target.stem}")
    rec.save(str(target))
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    joints = {arm: _log_arm_model(rr, rec, recording, arm) for arm in ARMS}
    _log_cell(rr, rec, recording)
    times = [rr.TimeColumn("sim_time", duration=np.asarray(recording.t, dtype=float))]
    for arm in ARMS:
        q = getattr(recording, f"q_{arm}")
        for k, joint in enumerate(joints[arm]):
            rec.send_columns(f"arms/{arm}/joints", indexes=times,
                             columns=joint.compute_transform_columns(q[:, k], clamp=False))
    _log_scalars(rr, rec, recording, times)
    previous_node = None
    for i, t in enumerate(recording.t):
        rec.set_time("sim_time", duration=float(t))
        rec.log("cable", rr.LineStrips3D([recording.cable_board[i]], radii=0.002,
                                         colors=[(20, 20, 20)]))
        if recording.clip_seated is not None and recording.context is not None:
            rec.log("clips", rr.Boxes3D.from_fields(colors=[
                SEATED_RGB if s else EMPTY_RGB for s in recording.clip_seated[i]]))
        node = str(recording.node[i])
        if node != previous_node:
            rec.log("log/node", rr.TextLog(node, level="INFO"))
            previous_node = node
    for event in recording.events or ():
        rec.set_time("sim_time", duration=event.time_s)
        where = f"{event.fixture} #{event.attempt}: " if event.fixture else ""
        rec.log("log/events", rr.TextLog(f"{event.kind}: {where}{event.detail}", level="INFO"))
    rec.flush()
    rec.disconnect()
    return target


def _log_arm_model(rr, rec, recording: RunRecording, arm: str) -> list:
    """Log one arm's URDF and base; returns its moving joints (7 arm joints, 2 fingers)."""
    from rerun.urdf import UrdfTree  # noqa: PLC0415

    tree = UrdfTree.from_file_path(panda_asset.mujoco_urdf_path(),
                                   entity_path_prefix=arm, frame_prefix=f"{arm}/")
    tree.log_urdf_to_recording(rec)
    T = _base_pose(recording, arm)
    rec.log(f"arms/{arm}/base", rr.Transform3D(
        translation=T[:3, 3], mat3x3=T[:3, :3], parent_frame="tf#/",
        child_frame=f"{arm}/{tree.root_link().name}"), static=True)
    names = (*panda_asset.ARM_JOINTS, *panda_asset.FINGER_JOINTS)
    return [tree.get_joint_by_name(name) for name in names]


def _base_pose(recording: RunRecording, arm: str) -> np.ndarray:
    """The recorded base pose, or the default board's for recordings without a context."""
    if recording.context is not None:
        return recording.context.T_board_base(arm)
    return BoardParams().base_pose(arm)


def _log_cell(rr, rec, recording: RunRecording) -> None:
    """The static cell: board, clips (as boxes at their mouths) and the desired shape."""
    context = recording.context
    size = context.board_size_m if context is not None else np.array(
        [BoardParams().length, BoardParams().width, BoardParams().thickness])
    rec.log("board", rr.Boxes3D(centers=[[size[0] / 2, size[1] / 2, -size[2] / 2]],
                                sizes=[size], colors=[(225, 210, 180)]), static=True)
    if context is None:
        return
    if context.n_clips:
        depth, seat, platform = context.clip_size_m.T
        centres = [T[:3, 3] - T[:3, 0] * d / 2 for T, d in zip(context.T_board_clip, depth,
                                                               strict=True)]
        quats = [_quat_xyzw(T[:3, :3]) for T in context.T_board_clip]
        rec.log("clips", rr.Boxes3D(
            centers=centres, sizes=np.column_stack([depth, np.full_like(depth, 0.012),
                                                    seat + 0.006]),
            quaternions=quats, colors=[EMPTY_RGB] * context.n_clips), static=False)
    if len(context.shape_board):
        xyz = np.column_stack([context.shape_board, np.full(len(context.shape_board), 5e-4)])
        rec.log("shape", rr.LineStrips3D([xyz], radii=0.001, colors=[(60, 60, 200)]),
                static=True)


def _log_scalars(rr, rec, recording: RunRecording, times: list) -> None:
    """Every scalar series as one column each (wrenches, stiffness, the status' inputs)."""
    def series(path: str, values: np.ndarray) -> None:
        rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(
            scalars=np.asarray(values, dtype=float)))

    for arm in ARMS:
        for kind in ("wrench", "wrench_true", "stiffness"):
            values = getattr(recording, f"{kind}_{arm}")
            if values is None:
                continue
            for k, axis in enumerate(AXES):
                series(f"plots/{arm}/{kind}/{axis}", values[:, k])
    # The DLO status' T and C as the skills read them: |f| at the follower and at the leader.
    series("plots/status/T", np.linalg.norm(recording.wrench_follower[:, :3], axis=1))
    series("plots/status/C", np.linalg.norm(recording.wrench_leader[:, :3], axis=1))


def _quat_xyzw(R: np.ndarray) -> list[float]:
    """Rotation matrix to a unit quaternion (x, y, z, w), as Rerun takes it."""
    from scipy.spatial.transform import Rotation  # noqa: PLC0415

    return [float(v) for v in Rotation.from_matrix(R).as_quat()]
