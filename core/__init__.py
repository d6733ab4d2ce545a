"""Clipwright core: fixture planning, simulation, skills and perception (no UI imports)."""

import os

# MuJoCo picks its GL backend at import time; headless rendering needs EGL on this machine.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
