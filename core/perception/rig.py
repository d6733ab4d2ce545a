"""A small simulated perception rig and the tracker's error against the simulator's truth.

The rig is either the work cell's board and overhead camera alone (built by
:mod:`core.sim.scene`, so placement and field of view are the cell's) with a cable and optional
gripper-like boxes hovering over it, or the full cell with its arms posed; tests and
``bench/perception_bench.py`` render it (colour, and depth as the RGB-D camera gives it) and
compare the tracker's observation with the cable's vertices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from core.errors import ParameterError
from core.perception.cable_tracker import CableTracker, TrackerParams
from core.perception.camera import PinholeCamera
from core.perception.rgbd import RgbdImage, look_renderer, render_rgbd
from core.shape.curve import nearest_segment, point_to_polyline
from core.sim import scene
from core.sim.cable import CableHandle, CableParams, add_cable, configure_cable_options

_WORLD_BODY = 0
_OCCLUDER_RGBA = (0.85, 0.85, 0.87, 1.0)  # the Franka hand's off-white, saturation ~0


@dataclass(frozen=True)
class Occluder:
    """A box hovering above the board like a gripper, hiding the cable below it.

    Attributes:
        centre_board: Box centre in the board frame, in [m].  # (3,)
        half_size_m: Half extents along the box's axes, in [m].  # (3,)
        yaw_deg: Rotation about the board's z axis, in [deg].
    """

    centre_board: tuple[float, float, float]
    half_size_m: tuple[float, float, float]
    yaw_deg: float = 0.0

    def __post_init__(self) -> None:
        if len(self.centre_board) != 3 or len(self.half_size_m) != 3:
            raise ParameterError("an occluder needs a 3-D centre and 3 half sizes")
        if min(self.half_size_m) <= 0.0:
            raise ParameterError(f"occluder half sizes must be > 0, got {self.half_size_m}")


@dataclass(frozen=True)
class HeightError:
    """Errors of an observed centre line's height z against the true one, in [m].

    Each observed point is compared with the true centre line's z at the point of the true
    polyline nearest to it in (x, y).

    Attributes:
        mean_m: Mean absolute height error.
        max_m: Largest absolute height error.
        bias_m: Mean signed error (observed minus true; negative: observed too low).
    """

    mean_m: float
    max_m: float
    bias_m: float


@dataclass(frozen=True)
class TrackingError:
    """Distances between an observed and the true cable centre line in the board plane, [m].

    Attributes:
        mean_m: Mean over every true vertex's distance to the observed polyline and every
            observed point's distance to the true polyline.
        max_m: Largest of those distances.
        head_m: Distance between the first observed point and the first true vertex.
        tail_m: Distance between the last observed point and the last true vertex.
    """

    mean_m: float
    max_m: float
    head_m: float
    tail_m: float


class CableRig:
    """A compiled scene with a cable and the overhead camera, ready to render.

    Build one with :meth:`board_only` (board, camera, cable, gripper-like boxes) or
    :meth:`work_cell` (the full cell of :func:`core.sim.scene.build_scene`, arms posed).

    Args:
        model: Compiled model whose world frame is the board frame, with the overhead camera.
        data: Its data, the cable placed and ``mj_forward`` run.
        cable: The cable's handle in ``model``.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, cable: CableHandle) -> None:
        self.model = model
        self.data = data
        self.cable = cable
        #: Image size (width, height) in [px] the rig renders and its trackers expect.
        self.size_px: tuple[int, int] = scene.CAMERA_SIZE_PX
        width, height = self.size_px
        self._renderer = mujoco.Renderer(model, height, width)

    def set_image_size(self, size_px: tuple[int, int], *, shadows: bool = True) -> None:
        """Render (and track) at ``size_px`` (width, height) [px], at most the camera's own.

        The field of view stays the camera's; fewer pixels cover it (for the resolution that
        still keeps the tracker's accuracy, see ``bench/perception_bench.py --size``). Without
        ``shadows`` the renderer is :func:`core.perception.rgbd.look_renderer`'s cheap one.
        """
        width, height = (int(v) for v in size_px)
        full_w, full_h = scene.CAMERA_SIZE_PX
        if not (0 < width <= full_w and 0 < height <= full_h):
            raise ParameterError(f"image size {size_px} must be within the camera's "
                                 f"{scene.CAMERA_SIZE_PX} px")
        self._renderer.close()
        self.size_px = (width, height)
        self._renderer = look_renderer(self.model, self.size_px, shadows=shadows)

    @classmethod
    def board_only(
        cls,
        points_board: np.ndarray,
        cable: CableParams | None = None,
        occluders: tuple[Occluder, ...] = (),
        board: scene.BoardParams | None = None,
    ) -> CableRig:
        """The board, the overhead camera, a cable and occluder boxes (no arms).

        Args:
            points_board: Polyline to lay the cable along, (M, 3) in [m], at least as long as
                the cable (see :func:`core.sim.cable.add_cable`).
            cable: Cable parameters; default :class:`CableParams`.
            occluders: Boxes hovering over the board, on a static body of their own.
            board: Board geometry (the camera is placed to see all of it).
        """
        board = board or scene.BoardParams()
        spec = mujoco.MjSpec()
        scene.add_board(spec, board)
        scene.add_overhead_camera(spec, board)
        configure_cable_options(spec, 0.002)
        handle = add_cable(spec, cable or CableParams(), points_board)
        # Not on the world body, so that excluding it in ray tests leaves the occluders in.
        holder = spec.worldbody.add_body(name="occluders")
        for k, occ in enumerate(occluders):
            yaw = math.radians(occ.yaw_deg)
            holder.add_geom(
                name=f"occluder_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(occ.half_size_m), pos=list(occ.centre_board),
                quat=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)],
                rgba=list(_OCCLUDER_RGBA), contype=0, conaffinity=0,
            )
        model = spec.compile()
        data = mujoco.MjData(model)
        handle.place(model, data)
        return cls(model, data, handle)

    @classmethod
    def work_cell(
        cls,
        points_board: np.ndarray,
        arm_qpos: dict[str, np.ndarray],
        cable: CableParams | None = None,
        board: scene.BoardParams | None = None,
    ) -> CableRig:
        """The full work cell with the cable laid along ``points_board`` and the arms posed.

        Args:
            points_board: Polyline to lay the cable along, (M, 3) in [m].
            arm_qpos: Joint angles (7,) in [rad] of the arms to pose, by arm name; the others
                keep their zero pose.
            cable: Cable parameters; default :class:`CableParams`.
            board: Board geometry.
        """
        cell = scene.build_scene(
            board=board, cable=cable or CableParams(), cable_points=points_board
        )
        data = mujoco.MjData(cell.model)
        for name, q in arm_qpos.items():
            if name not in cell.arms:
                raise ParameterError(f"unknown arm {name!r}; valid: {sorted(cell.arms)}")
            data.qpos[cell.arms[name].qpos_adr[:7]] = np.asarray(q, dtype=float)
        cell.cable.place(cell.model, data)
        return cls(cell.model, data, cell.cable)

    def close(self) -> None:
        """Free the renderer's GL context."""
        self._renderer.close()

    def __enter__(self) -> CableRig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def camera(self) -> PinholeCamera:
        """The overhead camera's pinhole model."""
        return PinholeCamera.from_mujoco(self.model, self.data, scene.CAMERA,
                                         size_px=self.size_px)

    def tracker(self, params: TrackerParams | None = None) -> CableTracker:
        """A tracker for this rig's cable and overhead camera (:meth:`CableTracker.for_cable`)."""
        return CableTracker.for_cable(self.model, self.data, scene.CAMERA, self.cable, params,
                                      size_px=self.size_px)

    def render(self) -> np.ndarray:
        """The overhead camera's RGB image, (H, W, 3) uint8."""
        self._renderer.update_scene(self.data, camera=scene.CAMERA)
        return self._renderer.render()

    def render_rgbd(self) -> RgbdImage:
        """The overhead camera's colour and depth (z-depth in [m]) images, registered."""
        return render_rgbd(self._renderer, self.data, scene.CAMERA)

    def vertices_board(self) -> np.ndarray:
        """The cable's vertex positions in the board frame (= world), (V, 3) in [m]."""
        return self.cable.vertex_positions(self.model, self.data)

    def hidden_fraction(self, samples_per_edge: int = 10) -> float:
        """Fraction of the cable's length hidden from the camera by bodies above it.

        Each edge is sampled ``samples_per_edge`` times; a sample is hidden when the ray from
        the camera to it meets a geom first. Geoms of the world body (the board, whose top the
        cable lies on) are left out; MuJoCo's ray test does not see the cable's own flex.
        """
        verts = self.vertices_board()
        t = (np.arange(samples_per_edge) + 0.5) / samples_per_edge
        edges = np.diff(verts, axis=0)
        samples = (verts[:-1, None] + t[None, :, None] * edges[:, None]).reshape(-1, 3)
        eye = self.camera().position_board
        geom = np.zeros(1, dtype=np.int32)
        hidden = 0
        for p in samples:
            # mj_ray returns the hit distance in units of ``vec``: below 1 means before p.
            dist = mujoco.mj_ray(self.model, self.data, eye, p - eye, None, 1, _WORLD_BODY, geom)
            hidden += 0.0 <= dist < 1.0
        return hidden / len(samples)


def sine_layout(
    board: scene.BoardParams,
    amplitude_m: float,
    periods: float,
    *,
    margin_m: float = 0.05,
    height_m: float = 0.002,
    samples: int = 400,
) -> np.ndarray:
    """A sine-wave cable layout along the board's long edge, centred across it.

    Args:
        board: Board geometry.
        amplitude_m: Amplitude across the board (y), in [m].
        periods: Number of periods over the board's length minus both margins.
        margin_m: Distance kept from the board's short edges, in [m].
        height_m: Height of the centre line above the board (the cable radius), in [m].
        samples: Number of polyline points.

    Returns:
        The polyline in the board frame, in [m].  # (samples, 3)
    """
    s = np.linspace(0.0, 1.0, samples)
    x = margin_m + (board.length - 2.0 * margin_m) * s
    y = board.width / 2.0 + amplitude_m * np.sin(2.0 * math.pi * periods * s)
    return np.column_stack([x, y, np.full(samples, height_m)])


def tracking_error(observed_board: np.ndarray, true_board: np.ndarray) -> TrackingError:
    """Compare an observed centre line with the true one in the board plane (x, y).

    Args:
        observed_board: Observed points, head first, in [m].  # (N, 2 or 3)
        true_board: True vertices (the simulator's), head first, in [m].  # (V, 2 or 3)
    """
    obs = np.asarray(observed_board, dtype=float)[:, :2]
    true = np.asarray(true_board, dtype=float)[:, :2]
    d = np.concatenate([point_to_polyline(true, obs), point_to_polyline(obs, true)])
    return TrackingError(
        mean_m=float(d.mean()),
        max_m=float(d.max()),
        head_m=float(np.linalg.norm(obs[0] - true[0])),
        tail_m=float(np.linalg.norm(obs[-1] - true[-1])),
    )


def height_error(observed_board: np.ndarray, true_board: np.ndarray) -> HeightError:
    """Compare an observed centre line's height with the true one's.

    Args:
        observed_board: Observed points in [m].  # (N, 3)
        true_board: True vertices (the simulator's) in [m].  # (V, 3)
    """
    obs = np.asarray(observed_board, dtype=float)
    true = np.asarray(true_board, dtype=float)
    segment, t = nearest_segment(obs[:, :2], true[:, :2])
    z_true = true[segment, 2] + t * (true[segment + 1, 2] - true[segment, 2])
    dz = obs[:, 2] - z_true
    return HeightError(mean_m=float(np.abs(dz).mean()), max_m=float(np.abs(dz).max()),
                       bias_m=float(dz.mean()))
