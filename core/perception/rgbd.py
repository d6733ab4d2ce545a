"""Colour and depth images of a simulated RGB-D camera, registered pixel for pixel.

The paper's overhead camera is Kinect-like: it reports colour and, per pixel, the z-depth, the
distance along the optical axis in [m]. ``mujoco.Renderer`` renders both from one scene update;
with depth rendering enabled, ``render()`` returns that metric z-depth (verified against the
board plane in ``tests/test_perception_depth.py``: the flat board reads the camera's height in
every pixel, not the longer ray distance).
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np


def look_renderer(
    model: mujoco.MjModel, size_px: tuple[int, int], *, shadows: bool = False
) -> mujoco.Renderer:
    """A renderer for perception looks: ``size_px`` (width, height) [px], shadows optional.

    Shadows and reflections cost most of a frame under software GL: the light's shadow map is
    a render of the whole scene at ``model.vis.quality.shadowsize`` (4096 px square in the
    work cell) before every image. The tracker segments the cable by hue, which shadows on the
    grey board do not change, so a look needs neither (``bench/perception_bench.py
    --no-shadows`` measures the accuracy and the cost).
    """
    width, height = (int(v) for v in size_px)
    renderer = mujoco.Renderer(model, height, width)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = shadows
    return renderer


class RgbdImage(NamedTuple):
    """One RGB-D frame.

    Attributes:
        rgb: Colour image.  # (H, W, 3) uint8
        depth_m: Z-depth per pixel in [m], registered with ``rgb``.  # (H, W) float32
    """

    rgb: np.ndarray
    depth_m: np.ndarray


def render_rgbd(renderer: mujoco.Renderer, data: mujoco.MjData, camera: str) -> RgbdImage:
    """Render a camera's colour and depth images of the same scene state.

    Args:
        renderer: The renderer; its depth rendering is left disabled afterwards.
        data: The simulation state to render (after ``mj_forward`` or ``mj_step``).
        camera: Camera name.

    Returns:
        The colour and depth images, each a copy the renderer will not overwrite.
    """
    renderer.update_scene(data, camera=camera)
    rgb = renderer.render().copy()
    renderer.enable_depth_rendering()
    try:
        depth = renderer.render().copy()
    finally:
        renderer.disable_depth_rendering()
    return RgbdImage(rgb, depth)
