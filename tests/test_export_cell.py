"""``clipwright export-cell``: the routing cell as MJCF that plain MuJoCo loads and steps."""

from __future__ import annotations

import shutil

import mujoco
import numpy as np
import pytest

from core.cli import main
from core.commands.route import ROUTE_GRIPPER_M
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import TWIST_DAMPING, build_route_scene

DEMO = "assets/shapes/route_demo.csv"


@pytest.mark.slow
def test_the_exported_cell_loads_elsewhere_in_plain_mujoco_and_steps(tmp_path) -> None:
    layout = plan_fixtures(load_shape(DEMO), PlanParams(gripper=ROUTE_GRIPPER_M))
    (tmp_path / "layout.json").write_text(layout.to_json())
    assert main(["export-cell", str(tmp_path / "layout.json"),
                 "--mjcf", str(tmp_path / "out" / "cell.xml")]) == 0
    assert any((tmp_path / "out" / "cell_meshes").glob("*.stl"))
    moved = shutil.move(tmp_path / "out", tmp_path / "elsewhere")  # the folder is self-contained
    model = mujoco.MjModel.from_xml_path(str(moved / "cell.xml"))
    original, _ = build_route_scene(layout, RouteParams())
    reference = original.model
    assert (model.nbody, model.ngeom, model.nmesh, model.nq) == (
        reference.nbody, reference.ngeom, reference.nmesh, reference.nq)
    # Values set on the compiled model after building (the cable's twist damping) survive.
    np.testing.assert_allclose(model.dof_damping, reference.dof_damping, rtol=1e-5)  # 6 digits
    assert np.allclose(model.dof_damping[original.cable.twist_dofs(reference)], TWIST_DAMPING)
    names = {model.body(i).name for i in range(model.nbody)}
    assert {f"{f.id}" for f in layout.fixtures} <= {n.split("/")[0] for n in names}
    data = mujoco.MjData(model)
    for _ in range(200):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)) and data.time == pytest.approx(200 * model.opt.timestep)


def test_a_missing_layout_is_one_line_and_exit_2(tmp_path, capsys) -> None:
    assert main(["export-cell", str(tmp_path / "nope.json"), "--mjcf",
                 str(tmp_path / "cell.xml")]) == 2
    assert "nope.json" in capsys.readouterr().err
    assert not (tmp_path / "cell.xml").exists()
