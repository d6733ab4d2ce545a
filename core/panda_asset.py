"""The Franka Panda asset: example-robot-data's ``panda.urdf``, the one source of its kinematics.

Pinocchio and yourdfpy read the original URDF (resolving ``package://`` themselves, or through
:func:`resolve_package_uri`). MuJoCo cannot read ``package://`` URIs or Collada meshes, so
:func:`mujoco_urdf_path` writes a resolved copy into a cache directory on first use: absolute
mesh paths, every ``.dae`` visual mesh converted to ``.obj`` with trimesh, and a ``<mujoco>``
compiler block that keeps visual geoms and every link body (MuJoCo's URDF defaults would drop
the visuals and fuse the flange and hand into link 7). The cache is keyed by the URDF's content
hash and the package's directory (the copy holds absolute paths into it, so a second virtual
environment gets its own copy), a copy naming a mesh that no longer exists is rebuilt, and it
lives in ``$CLIPWRIGHT_CACHE/panda`` (default ``~/.cache/clipwright/panda``), never in the
repository.
"""

from __future__ import annotations

import hashlib
import os
import re
import sysconfig
from functools import cache
from pathlib import Path

import trimesh
import yourdfpy

from core.atomic import write_atomic, write_atomic_with
from core.errors import SceneError

PACKAGE = "example-robot-data"
URDF_RELATIVE = "robots/panda_description/urdf/panda.urdf"
ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS: tuple[str, ...] = ("panda_finger_joint1", "panda_finger_joint2")
FLANGE_LINK = "panda_link8"
HAND_LINK = "panda_hand"
TCP_LINK = "panda_hand_tcp"
FINGER_LINKS: tuple[str, ...] = ("panda_leftfinger", "panda_rightfinger")

_PACKAGE_URI = re.compile(r"package://([^/]+)/(.*)")
# Bump when the conversion below changes, so stale caches are rebuilt rather than trusted.
_CONVERTER_VERSION = "1"
_MUJOCO_BLOCK = (
    '<mujoco><compiler strippath="false" discardvisual="false" fusestatic="false" '
    'balanceinertia="false" angle="radian"/></mujoco>'
)


@cache
def share_dir() -> Path:
    """The directory holding the ``example-robot-data`` package (Pinocchio's package dir)."""
    # example-robot-data is a cmeel wheel: its files sit under site-packages/cmeel.prefix/share.
    paths = sysconfig.get_paths()
    candidates = [Path(paths[key]) / "cmeel.prefix" / "share" for key in ("purelib", "platlib")]
    for base in candidates:
        if (base / PACKAGE / URDF_RELATIVE).is_file():
            return base
    raise SceneError(
        f"{PACKAGE} is not installed: {URDF_RELATIVE} not found under "
        f"{', '.join(str(c) for c in candidates)}; install example-robot-data==6.0.0"
    )


def panda_urdf_path() -> Path:
    """The original ``panda.urdf`` (``package://`` meshes), for Pinocchio and yourdfpy."""
    return share_dir() / PACKAGE / URDF_RELATIVE


def resolve_package_uri(fname: str) -> str:
    """Map a ``package://pkg/rel`` URI to an absolute path; other names are returned unchanged.

    Usable as yourdfpy's ``filename_handler`` (called with the keyword ``fname``).
    """
    match = _PACKAGE_URI.fullmatch(fname)
    if match is None:
        return fname
    return str(share_dir() / match.group(1) / match.group(2))


def load_yourdfpy(**kwargs: object):
    """Load ``panda.urdf`` with yourdfpy, meshes resolved; ``kwargs`` go to ``URDF.load``."""
    return yourdfpy.URDF.load(
        str(panda_urdf_path()), filename_handler=resolve_package_uri, **kwargs
    )


def cache_root() -> Path:
    """Root of Clipwright's generated-asset cache (``$CLIPWRIGHT_CACHE`` or ``~/.cache``)."""
    env = os.environ.get("CLIPWRIGHT_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "clipwright"


def mujoco_urdf_path() -> Path:
    """A MuJoCo-readable copy of ``panda.urdf``, built in the cache on first use.

    Returns:
        Path of the resolved URDF: absolute mesh paths, ``.obj`` visual meshes, and a
        ``<mujoco>`` compiler block keeping visual geoms and the flange/hand bodies.
    """
    source = panda_urdf_path()
    text = source.read_text()
    key = _CONVERTER_VERSION + str(share_dir()) + text
    digest = hashlib.sha1(key.encode()).hexdigest()[:12]
    out_dir = cache_root() / "panda" / digest
    target = out_dir / "panda_mujoco.urdf"
    if target.is_file() and _meshes_exist(target):
        return target
    out_dir.mkdir(parents=True, exist_ok=True)

    def convert(match: re.Match) -> str:
        path = Path(resolve_package_uri(match.group(1)))
        if not path.is_file():
            raise SceneError(f"{source}: mesh {match.group(1)} not found at {path}")
        if path.suffix.lower() == ".dae":
            path = _dae_to_obj(path, out_dir / "meshes" / path.parent.name / f"{path.stem}.obj")
        return f'filename="{path}"'

    resolved = re.sub(r'filename="([^"]+)"', convert, text)
    resolved = re.sub(r"(<robot[^>]*>)", r"\1" + _MUJOCO_BLOCK, resolved, count=1)
    return write_atomic(target, resolved)


def _meshes_exist(urdf: Path) -> bool:
    """Whether every mesh a resolved URDF names is still on disk."""
    names = re.findall(r'filename="([^"]+)"', urdf.read_text())
    return all(Path(name).is_file() for name in names)


def _dae_to_obj(dae: Path, obj: Path) -> Path:
    """Convert one Collada mesh to a single Wavefront mesh (materials dropped) if not cached."""
    if obj.is_file():
        return obj
    mesh = trimesh.load(dae, force="mesh")
    obj.parent.mkdir(parents=True, exist_ok=True)
    write_atomic_with(obj, lambda tmp: mesh.export(tmp, file_type="obj", include_texture=False))
    return obj
