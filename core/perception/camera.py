"""Pinhole model of a MuJoCo camera: intrinsics, pose, pixel rays and their board-plane hits.

Pixel coordinates are (col, row) floats with pixel centres at integers and row 0 at the top of
the image, the convention of :mod:`core.shape.skeleton` and of ``mujoco.Renderer.render``.
MuJoCo renders with square pixels and takes ``fovy`` as the vertical field of view, so
``f = (H / 2) / tan(fovy / 2)`` in [px] on both axes and the principal point is the image centre,
``((W - 1) / 2, (H - 1) / 2)`` in this convention.

Camera frame: MuJoCo's, x to the right of the image, y up, looking along -z. The board frame is
the work cell's world frame (see :mod:`core.sim.scene`) unless a ``T_world_board`` is given.

Depth is z-depth, as ``mujoco.Renderer`` renders it with depth rendering enabled (and as a
Kinect-like RGB-D camera reports it): the distance along the optical axis, not along the ray,
so a point seen at pixel ``uv`` with depth ``z`` lies ``z / cos(angle between ray and axis)``
from the optical centre (:meth:`PinholeCamera.pixels_at_depth`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from core.errors import ParameterError
from core.validate import at_least

# Rays closer than this to parallel with the plane have no usable intersection.
_MIN_RAY_NORMAL_COS = 1e-6


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """An ideal pinhole camera looking at the board.

    Attributes:
        K: Intrinsic matrix in [px], pixel centres at integers.  # (3, 3)
        T_board_camera: Camera pose in the board frame (MuJoCo camera axes).  # (4, 4)
        width_px: Image width in [px].
        height_px: Image height in [px].
    """

    K: np.ndarray
    T_board_camera: np.ndarray
    width_px: int
    height_px: int

    def __post_init__(self) -> None:
        at_least("width_px", self.width_px, 1)
        at_least("height_px", self.height_px, 1)
        K = np.array(self.K, dtype=float)
        T = np.array(self.T_board_camera, dtype=float)
        if K.shape != (3, 3) or not np.isfinite(K).all() or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ParameterError(f"K must be a finite (3, 3) matrix with fx, fy > 0, got {K}")
        if T.shape != (4, 4) or not np.isfinite(T).all():
            raise ParameterError(f"T_board_camera must be a finite (4, 4) matrix, got {T.shape}")
        if not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6):
            raise ParameterError("T_board_camera's rotation block is not orthonormal")
        K.setflags(write=False)
        T.setflags(write=False)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "T_board_camera", T)

    @classmethod
    def from_fovy(
        cls, fovy_deg: float, size_px: tuple[int, int], T_board_camera: np.ndarray
    ) -> PinholeCamera:
        """A camera with MuJoCo's intrinsics for a vertical field of view.

        Args:
            fovy_deg: Vertical field of view in [deg], in (0, 180).
            size_px: Image (width, height) in [px].
            T_board_camera: Camera pose in the board frame.  # (4, 4)
        """
        if not 0.0 < float(fovy_deg) < 180.0:
            raise ParameterError(f"fovy_deg must be in (0, 180), got {fovy_deg}")
        width, height = (at_least("image size", int(v), 1) for v in size_px)
        f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
        K = np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])
        return cls(K, T_board_camera, width, height)

    @classmethod
    def from_mujoco(
        cls,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        camera: str,
        *,
        size_px: tuple[int, int] | None = None,
        T_world_board: np.ndarray | None = None,
    ) -> PinholeCamera:
        """The pinhole model of a named camera in a simulated scene.

        Args:
            model: Compiled model.
            data: Its data after ``mj_forward`` (the camera pose is read from ``cam_xpos`` and
                ``cam_xmat``).
            camera: Camera name.
            size_px: Rendered image (width, height) in [px]; default the camera's
                ``resolution``.
            T_world_board: Board pose in the world frame; default identity (the work cell's
                world frame is the board frame).  # (4, 4)

        Raises:
            ParameterError: No such camera, or it is orthographic or uses sensor-size
                intrinsics (not modelled here).
        """
        cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise ParameterError(f"model has no camera named {camera!r}; cameras: {names}")
        if model.cam_projection[cam] != mujoco.mjtProjection.mjPROJ_PERSPECTIVE:
            raise ParameterError(f"camera {camera!r} is not a perspective camera")
        if np.any(model.cam_sensorsize[cam] > 0):
            raise ParameterError(
                f"camera {camera!r} uses sensorsize/focal intrinsics; only fovy cameras are "
                "supported"
            )
        size = tuple(model.cam_resolution[cam]) if size_px is None else size_px
        T_world_camera = np.eye(4)
        T_world_camera[:3, :3] = data.cam_xmat[cam].reshape(3, 3)
        T_world_camera[:3, 3] = data.cam_xpos[cam]
        T_board_world = np.eye(4) if T_world_board is None else _inverse(T_world_board)
        return cls.from_fovy(float(model.cam_fovy[cam]), size, T_board_world @ T_world_camera)

    @property
    def position_board(self) -> np.ndarray:
        """Optical centre, (3,) in the board frame, in [m]."""
        return self.T_board_camera[:3, 3].copy()

    @property
    def optical_axis_board(self) -> np.ndarray:
        """Unit viewing direction (the camera's -z axis), (3,) in the board frame."""
        return -self.T_board_camera[:3, 2].copy()

    def rays_board(self, uv_px: np.ndarray) -> np.ndarray:
        """Unit directions, in the board frame, of the rays through pixels.

        Args:
            uv_px: Pixel positions (col, row).  # (N, 2)

        Returns:
            Unit ray directions from :attr:`position_board`.  # (N, 3)
        """
        uv = _points(uv_px, 2, "uv_px")
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        # Image rows grow downwards while the camera's y axis points up; it looks along -z.
        d_cam = np.column_stack(
            [(uv[:, 0] - cx) / fx, -(uv[:, 1] - cy) / fy, -np.ones(len(uv))]
        )
        d = d_cam @ self.T_board_camera[:3, :3].T
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def pixels_to_plane(
        self, uv_px: np.ndarray, height_m: float | np.ndarray = 0.0
    ) -> np.ndarray:
        """Intersect the rays through pixels with planes z = ``height_m`` of the board frame.

        Args:
            uv_px: Pixel positions (col, row).  # (N, 2)
            height_m: Height of the plane above the board surface in [m] (e.g. the cable's
                radius, the height of its centre line when it lies on the board): one for
                all pixels, or one per pixel.  # scalar or (N,)

        Returns:
            Board-frame points on the planes, z = ``height_m``, in [m].  # (N, 3)

        Raises:
            ParameterError: A ray is parallel to the plane or meets it behind the camera, or
                the heights do not match the pixels.
        """
        d = self.rays_board(uv_px)
        height = np.asarray(height_m, dtype=float)
        if height.shape not in ((), (len(d),)) or not np.isfinite(height).all():
            raise ParameterError(
                f"height_m must be a finite scalar or ({len(d)},) array, got {height.shape}"
            )
        origin = self.T_board_camera[:3, 3]
        dz = d[:, 2]
        if np.any(np.abs(dz) < _MIN_RAY_NORMAL_COS):
            raise ParameterError("a pixel ray is parallel to the board plane")
        t = (height - origin[2]) / dz
        if np.any(t <= 0.0):
            raise ParameterError(
                f"the plane z = {np.max(height):g} m lies behind the camera for some pixels"
            )
        points = origin + t[:, None] * d
        points[:, 2] = height  # exact, not rounded by the intersection
        return points

    def pixels_at_depth(self, uv_px: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
        """Back-project pixels with known z-depths to board-frame points.

        Args:
            uv_px: Pixel positions (col, row).  # (N, 2)
            depth_m: Z-depth of each pixel (distance along the optical axis, as a depth image
                holds it) in [m], > 0.  # (N,)

        Returns:
            The points on the pixels' rays at those depths, board frame, in [m].  # (N, 3)

        Raises:
            ParameterError: The depths do not match the pixels or are not finite and > 0.
        """
        d = self.rays_board(uv_px)
        depth = np.asarray(depth_m, dtype=float)
        if depth.shape != (len(d),) or not np.isfinite(depth).all() or np.any(depth <= 0.0):
            raise ParameterError(
                f"depth_m must be ({len(d)},) finite depths > 0, got shape {depth.shape}"
            )
        # Unit rays: the distance along the ray is the z-depth over the ray's axis cosine.
        along_ray = depth / (d @ self.optical_axis_board)
        return self.T_board_camera[:3, 3] + along_ray[:, None] * d

    def project(self, points_board: np.ndarray) -> np.ndarray:
        """Project board-frame points to pixel positions (col, row).

        Args:
            points_board: Points in front of the camera, in [m].  # (N, 3)

        Returns:
            Pixel positions, possibly outside the image.  # (N, 2)
        """
        p = _points(points_board, 3, "points_board")
        R, o = self.T_board_camera[:3, :3], self.T_board_camera[:3, 3]
        p_cam = (p - o) @ R
        depth = -p_cam[:, 2]
        if np.any(depth <= 0.0):
            raise ParameterError("cannot project points behind the camera")
        u = self.K[0, 0] * p_cam[:, 0] / depth + self.K[0, 2]
        v = -self.K[1, 1] * p_cam[:, 1] / depth + self.K[1, 2]
        return np.column_stack([u, v])

    def metres_per_pixel(self, height_m: float = 0.0) -> float:
        """Ground sampling distance at the image centre on the plane z = ``height_m``, in [m/px]."""
        centre = self.K[:2, 2]
        hits = self.pixels_to_plane(np.array([centre, centre + [1.0, 0.0]]), height_m)
        return float(np.linalg.norm(hits[1] - hits[0]))


def _points(values: np.ndarray, dim: int, name: str) -> np.ndarray:
    p = np.asarray(values, dtype=float)
    if p.ndim != 2 or p.shape[1] != dim or not np.isfinite(p).all():
        raise ParameterError(f"{name} must be a finite (N, {dim}) array, got shape {p.shape}")
    return p


def _inverse(T: np.ndarray) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ParameterError(f"T_world_board must be (4, 4), got {T.shape}")
    inv = np.eye(4)
    inv[:3, :3] = T[:3, :3].T
    inv[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return inv
