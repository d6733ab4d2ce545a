import math

import core  # noqa: F401  (sets MUJOCO_GL=egl before mujoco is imported)

# isort: split
import cv2
import mujoco
import numpy as np
import pytest

from core.errors import ParameterError
from core.perception.camera import PinholeCamera
from core.perception.segment import segment_cable


def _pose(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _tilted():
    # Looking down at the board from the side: 30 deg about x, 20 deg about z.
    a, b = math.radians(30.0), math.radians(20.0)
    Rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    Rz = np.array([[math.cos(b), -math.sin(b), 0], [math.sin(b), math.cos(b), 0], [0, 0, 1]])
    return _pose(Rz @ Rx, [0.3, -0.1, 0.5])


def test_intrinsics_follow_mujoco_fovy():
    cam = PinholeCamera.from_fovy(65.0, (640, 480), np.eye(4))
    f = 240.0 / math.tan(math.radians(32.5))
    np.testing.assert_allclose(cam.K, [[f, 0, 319.5], [0, f, 239.5], [0, 0, 1]])
    assert f == pytest.approx(376.7245, abs=1e-4)


def test_straight_down_camera_maps_pixels_to_the_board():
    cam = PinholeCamera.from_fovy(65.0, (640, 480), _pose(np.eye(3), [0.35, 0.2, 0.45]))
    f = cam.K[0, 0]
    uv = np.array([[319.5, 239.5], [319.5 + f, 239.5], [319.5, 239.5 + f]])
    hits = cam.pixels_to_plane(uv, 0.0)
    # Image right is board +x, image down is board -y; one focal length off-centre is 45 deg.
    np.testing.assert_allclose(hits, [[0.35, 0.2, 0.0], [0.8, 0.2, 0.0], [0.35, -0.25, 0.0]])
    assert cam.metres_per_pixel(0.0) == pytest.approx(0.45 / f, rel=1e-9)
    assert cam.metres_per_pixel(0.05) == pytest.approx(0.40 / f, rel=1e-9)


def test_projection_inverts_the_plane_intersection():
    cam = PinholeCamera.from_fovy(50.0, (320, 240), _tilted())
    rng = np.random.default_rng(3)
    uv = rng.uniform([0, 120], [319, 239], size=(200, 2))
    hits = cam.pixels_to_plane(uv, 0.01)
    np.testing.assert_allclose(hits[:, 2], 0.01)
    np.testing.assert_allclose(cam.project(hits), uv, atol=1e-9)
    rays = cam.rays_board(uv)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0)


@pytest.mark.slow
def test_from_mujoco_matches_the_renderer():
    """Red balls rendered by a tilted camera appear where the model projects them."""
    # Clear of the floor plane, which would otherwise cut off part of each ball.
    balls = np.array([[0.0, 0.0, 0.02], [0.15, 0.08, 0.01], [-0.12, 0.1, 0.04], [0.1, -0.09, 0.01]])
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1],
                            rgba=[0.55, 0.45, 0.35, 1])
    spec.worldbody.add_light(pos=[0, 0, 2], dir=[0, 0, -1])
    # Emissive balls render flat, so shading cannot shift their mask's centroid.
    spec.add_material(name="glow", rgba=[0.8, 0.1, 0.1, 1], emission=1.0)
    for b in balls:
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.008, 0, 0], pos=b,
                                material="glow")
    spec.worldbody.add_camera(name="side", pos=[0.05, -0.35, 0.4], xyaxes=[1, 0.1, 0, 0, 0.7, 0.6],
                              fovy=55.0)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with mujoco.Renderer(model, 240, 320) as renderer:
        renderer.update_scene(data, camera="side")
        rgb = renderer.render()
    cam = PinholeCamera.from_mujoco(model, data, "side", size_px=(320, 240))
    np.testing.assert_allclose(cam.T_board_camera[:3, :3] @ cam.T_board_camera[:3, :3].T,
                               np.eye(3), atol=1e-9)
    mask = segment_cable(rgb)
    n, _, _, centroids = cv2.connectedComponentsWithStats(mask)
    assert n - 1 == len(balls)
    expected = cam.project(balls)
    for uv in expected:
        nearest = np.min(np.linalg.norm(centroids[1:] - uv, axis=1))
        assert nearest < 0.3


def test_from_mujoco_honours_the_board_pose():
    spec = mujoco.MjSpec()
    spec.worldbody.add_camera(name="top", pos=[1.0, 2.0, 0.5], fovy=60.0, resolution=[64, 48])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    T_world_board = _pose(np.eye(3), [1.0, 2.0, 0.1])
    cam = PinholeCamera.from_mujoco(model, data, "top", T_world_board=T_world_board)
    assert (cam.width_px, cam.height_px) == (64, 48)
    np.testing.assert_allclose(cam.position_board, [0.0, 0.0, 0.4])
    np.testing.assert_allclose(cam.pixels_to_plane(np.array([[31.5, 23.5]])), [[0, 0, 0]],
                               atol=1e-12)


def test_invalid_cameras_and_planes_are_rejected():
    spec = mujoco.MjSpec()
    spec.worldbody.add_camera(name="top", pos=[0, 0, 0.5])
    model = spec.compile()
    data = mujoco.MjData(model)
    with pytest.raises(ParameterError, match=r"no camera named 'nope'; cameras: \['top'\]"):
        PinholeCamera.from_mujoco(model, data, "nope")
    cam = PinholeCamera.from_fovy(60.0, (64, 48), _pose(np.eye(3), [0, 0, 0.5]))
    with pytest.raises(ParameterError, match="behind the camera"):
        cam.pixels_to_plane(np.array([[10.0, 10.0]]), 1.0)
    with pytest.raises(ParameterError, match="behind the camera"):
        cam.project(np.array([[0.0, 0.0, 1.0]]))
    with pytest.raises(ParameterError, match="fovy_deg"):
        PinholeCamera.from_fovy(180.0, (64, 48), np.eye(4))
    with pytest.raises(ParameterError, match="not orthonormal"):
        PinholeCamera.from_fovy(60.0, (64, 48), np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ParameterError, match=r"finite \(N, 2\)"):
        cam.rays_board(np.array([1.0, 2.0]))
