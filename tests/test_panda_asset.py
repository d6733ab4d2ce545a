"""The Panda asset: resolved URDF for MuJoCo, original for Pinocchio and yourdfpy."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from core import panda_asset


def test_original_urdf_keeps_package_uris():
    text = panda_asset.panda_urdf_path().read_text()
    assert "package://example-robot-data/" in text


def test_resolve_package_uri_maps_to_existing_file_and_passes_others():
    uri = "package://example-robot-data/robots/panda_description/meshes/collision/hand.stl"
    assert Path(panda_asset.resolve_package_uri(fname=uri)).is_file()
    assert panda_asset.resolve_package_uri("/abs/mesh.stl") == "/abs/mesh.stl"


def test_mujoco_urdf_is_cached_with_obj_meshes(tmp_path, monkeypatch):
    monkeypatch.setenv("CLIPWRIGHT_CACHE", str(tmp_path))
    path = panda_asset.mujoco_urdf_path()
    assert path.is_relative_to(tmp_path)
    meshes = [m.get("filename") for m in ET.parse(path).getroot().iter("mesh")]
    assert meshes and not any(m.startswith("package://") or m.endswith(".dae") for m in meshes)
    assert all(Path(m).is_file() for m in meshes)
    assert len({m for m in meshes if m.endswith(".obj")}) == 10  # link0-7, hand, finger
    mtime = path.stat().st_mtime_ns
    assert panda_asset.mujoco_urdf_path() == path  # second call reuses the cache
    assert path.stat().st_mtime_ns == mtime


def test_a_cached_copy_naming_a_vanished_mesh_is_rebuilt(tmp_path, monkeypatch):
    """A copy written from a virtual environment that is gone (its absolute paths dangle)."""
    monkeypatch.setenv("CLIPWRIGHT_CACHE", str(tmp_path))
    path = panda_asset.mujoco_urdf_path()
    text = path.read_text()
    gone = str(panda_asset.share_dir()).replace("/site-packages/", "/site-packages-gone/")
    path.write_text(text.replace(str(panda_asset.share_dir()), gone))
    rebuilt = panda_asset.mujoco_urdf_path()
    assert rebuilt == path and gone not in rebuilt.read_text()
    meshes = [m.get("filename") for m in ET.parse(rebuilt).getroot().iter("mesh")]
    assert all(Path(m).is_file() for m in meshes)


def test_mujoco_reads_the_resolved_urdf_with_all_links():
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_path(str(panda_asset.mujoco_urdf_path()))
    assert model.nv == 9
    for link in (panda_asset.FLANGE_LINK, panda_asset.HAND_LINK, panda_asset.TCP_LINK):
        assert model.body(link).id > 0  # not fused into link 7
    assert int((model.geom_contype == 0).sum()) == 11  # visuals kept (finger twice)


def test_yourdfpy_loads_the_same_urdf_with_meshes():
    robot = panda_asset.load_yourdfpy(load_meshes=True)
    assert set(panda_asset.ARM_JOINTS) <= set(robot.joint_names)
    assert len(robot.scene.geometry) >= 10
