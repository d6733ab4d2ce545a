"""A recorded run as one standalone HTML page that plays in any browser, with no server.

The scene is built on a private viser server (loopback, an ephemeral port, never shown to
anyone) and captured with its scene serializer (``ViserServer.get_scene_serializer``): the
board, both arms (viser's URDF display of the simulator's ``panda.urdf``), the clips coloured
by their state, the desired shape, the cable and a label with the active skill node. Frames are
sampled at ``fps`` of simulated time and separated by ``insert_sleep``, so viser's player shows
the run at real (simulated) speed with its own play/pause button, speed menu and time slider.
The page (``StateSerializer.as_html``) embeds viser's client and the compressed scene.
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import numpy as np
import viser
import viser.transforms as vtf
from viser.extras import ViserUrdf

from core import panda_asset, validate
from core.atomic import write_atomic
from core.recording.run_recording import RunRecording
from core.sim.scene import BoardParams
from workbench.camera_presets import BOARD_VIEW_HEIGHT_M, BOARD_VIEW_TILT_M, FOV_RAD
from workbench.clip_mesh import clip_mesh, yaw_wxyz
from workbench.robots import ARM_COLOUR, URDF_DOF, MeshDetail

ARMS = ("leader", "follower")
COLOUR_BOARD = (225, 210, 180)
COLOUR_CABLE = (20, 20, 20)
COLOUR_SHAPE = (60, 60, 200)
COLOUR_SEATED = (40, 170, 60)
COLOUR_EMPTY = (200, 200, 200)
#: Default frames per second of simulated time in the page.
DEFAULT_FPS = 10.0


def write_replay_html(recording: RunRecording, path: str | os.PathLike, *,
                      fps: float = DEFAULT_FPS, detail: MeshDetail = "collision") -> Path:
    """Write ``recording`` as a standalone HTML page to ``path``; returns the path.

    Args:
        recording: The run.
        path: The HTML file.
        fps: Frames per second of simulated time (more: smoother and larger).
        detail: Arm meshes: ``collision`` (coarse, light for software WebGL) or ``visual``.
    """
    validate.positive("fps", fps)
    with contextlib.redirect_stdout(io.StringIO()):  # the private server's banner
        server = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        html = _serialize(server, recording, fps, detail)
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
    return write_atomic(path, html)


def _free_port() -> int:
    import socket  # noqa: PLC0415

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _serialize(server: viser.ViserServer, recording: RunRecording, fps: float,
               detail: MeshDetail) -> str:
    scene = server.scene
    scene.set_up_direction("+z")
    length, width, _ = _board_size(recording)
    # The workbench's board view: high above the arms with a narrow field of view, since a
    # camera at arm height looks through the nearer arm.
    server.initial_camera.up = (0.0, 0.0, 1.0)
    server.initial_camera.fov = float(FOV_RAD)
    server.initial_camera.look_at = (length / 2, width / 2, 0.0)
    server.initial_camera.position = (length / 2, width / 2 - BOARD_VIEW_TILT_M,
                                      BOARD_VIEW_HEIGHT_M)
    scene.configure_environment_map(hdri=None)  # as the workbench: cheap for software WebGL
    scene.configure_default_lights(enabled=True, cast_shadow=False)
    _add_board(scene, recording)
    clips = _add_clips(scene, recording)
    arms = _add_arms(server, recording, detail)
    serializer = server.get_scene_serializer()
    cable = None
    label = None
    shown: dict[str, np.ndarray] = {}
    for i in _frame_indices(recording, fps):
        for arm in ARMS:
            q = getattr(recording, f"q_{arm}")[i][:URDF_DOF]
            if arm not in shown or np.abs(q - shown[arm]).max() > 1e-4:
                arms[arm].update_cfg(q)
                shown[arm] = q
        points = recording.cable_board[i]
        segments = np.stack([points[:-1], points[1:]], axis=1).astype(np.float32)
        if cable is None:
            cable = scene.add_line_segments("/run/cable", segments, colors=COLOUR_CABLE,
                                            thickness=0.004)
        else:
            cable.points = segments
        if clips is not None and recording.clip_seated is not None:
            clips.batched_colors = np.array(
                [COLOUR_SEATED if s else COLOUR_EMPTY for s in recording.clip_seated[i]],
                dtype=np.uint8)
        text = f"t = {recording.t[i]:.1f} s  {recording.node[i]}"
        if label is None:
            label = scene.add_label("/run/node", text, position=(0.0, -0.05, 0.3))
        else:
            label.text = text
        serializer.insert_sleep(1.0 / fps)
    return serializer.as_html()


def _frame_indices(recording: RunRecording, fps: float) -> list[int]:
    """The recording's frames at ``fps`` of simulated time, the last one included."""
    times = np.arange(recording.t[0], recording.t[-1], 1.0 / fps)
    indices = np.searchsorted(recording.t, times, side="right") - 1
    return [*dict.fromkeys(int(i) for i in np.clip(indices, 0, len(recording) - 1)),
            len(recording) - 1]


def _board_size(recording: RunRecording) -> tuple[float, float, float]:
    """Board length, width and thickness, in [m] (the default board's without a context)."""
    if recording.context is not None:
        return tuple(float(v) for v in recording.context.board_size_m)
    board = BoardParams()
    return board.length, board.width, board.thickness


def _add_board(scene: viser.SceneApi, recording: RunRecording) -> None:
    context = recording.context
    length, width, thickness = _board_size(recording)
    scene.add_box("/board", dimensions=(length, width, thickness),
                  position=(length / 2, width / 2, -thickness / 2), color=COLOUR_BOARD)
    scene.add_grid("/board/grid", width=length, height=width, cell_size=0.05,
                   section_size=0.1, position=(0.0, 0.0, thickness / 2 + 1e-4))
    if context is not None and len(context.shape_board) > 1:
        xyz = np.column_stack([context.shape_board, np.full(len(context.shape_board), 1e-3)])
        scene.add_line_segments("/desired_shape", np.stack([xyz[:-1], xyz[1:]], axis=1),
                                colors=COLOUR_SHAPE, thickness=0.002)


def _add_clips(scene: viser.SceneApi, recording: RunRecording) -> viser.BatchedMeshHandle | None:
    """One batched clip mesh per clip of the context (None without one)."""
    context = recording.context
    if context is None or context.n_clips == 0:
        return None
    depth, seat, platform = context.clip_size_m[0]
    mesh = clip_mesh(float(depth), float(seat), float(platform))
    positions = np.array([[T[0, 3], T[1, 3], 0.0] for T in context.T_board_clip])
    wxyzs = np.array([yaw_wxyz(T[:2, 0]) for T in context.T_board_clip])
    return scene.add_batched_meshes_simple(
        "/clips", vertices=mesh.vertices, faces=mesh.faces, batched_wxyzs=wxyzs,
        batched_positions=positions,
        batched_colors=np.tile(np.array(COLOUR_EMPTY, dtype=np.uint8), (context.n_clips, 1)))


def _add_arms(server: viser.ViserServer, recording: RunRecording,
              detail: MeshDetail) -> dict[str, ViserUrdf]:
    """Both arms at the recorded bases (the default board's for recordings without them)."""
    collision = detail == "collision"
    urdf = panda_asset.load_yourdfpy(
        build_scene_graph=not collision, load_meshes=not collision,
        build_collision_scene_graph=collision, load_collision_meshes=collision)
    arms = {}
    for arm in ARMS:
        T = (recording.context.T_board_base(arm) if recording.context is not None
             else BoardParams().base_pose(arm))
        server.scene.add_frame(f"/arms/{arm}", show_axes=False, position=T[:3, 3],
                               wxyz=vtf.SO3.from_matrix(T[:3, :3]).wxyz)
        arms[arm] = ViserUrdf(server, urdf, root_node_name=f"/arms/{arm}",
                              load_meshes=not collision, load_collision_meshes=collision,
                              collision_mesh_color_override=ARM_COLOUR)
    return arms


def export_from_workbench(state: object, folder: Path, name: str, client_id: int | None) -> None:
    """The Session panel's "Export replay HTML": the run on display to ``folder/<name>.html``.

    The page is written on its own thread (it takes seconds); the tab that asked is told where
    it went, or why not, through the state's notifications.
    """
    import threading  # noqa: PLC0415

    from core.errors import ClipwrightError  # noqa: PLC0415
    from workbench.session_store import validate_name  # noqa: PLC0415

    title = "Export replay HTML"
    source = state.snapshot().source
    recording = None if source is None else source.recording()
    try:
        stem = validate_name(name)
    except ClipwrightError as exc:
        state.notify(title, str(exc), client_id=client_id)
        return
    if recording is None or len(recording) < 2:
        state.notify(title, "no run on display to export: start or open one first",
                     client_id=client_id)
        return

    def work() -> None:
        try:
            path = write_replay_html(recording, folder / f"{stem}.html")
        except (ClipwrightError, OSError) as exc:
            state.notify(title, f"could not write the page: {exc}", client_id=client_id)
            return
        state.notify(title, f"wrote `{path}` ({len(recording)} frames); it opens in any "
                     "browser without a server", error=False, client_id=client_id)

    threading.Thread(target=work, name="replay-html-export", daemon=True).start()
