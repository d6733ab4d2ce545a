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
