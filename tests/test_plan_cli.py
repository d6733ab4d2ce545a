"""`clipwright plan` end to end: outputs, one-line errors with exit 2, nothing written on error."""

import io
import json

import matplotlib.image as mpimg
import numpy as np
import pytest

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.planning.plot import render_layout_png
from core.shape.loaders import load_shape
from workbench.cli import main

SHAPES = "assets/shapes"


def test_plan_writes_layout_and_plot(tmp_path, capsys):
    out, plot = tmp_path / "layout.json", tmp_path / "layout.png"
    code = main(["plan", f"{SHAPES}/polyline.csv", "--out", str(out), "--plot", str(plot)])
    assert code == 0
    doc = json.loads(out.read_text())
    assert doc["schema"] == "clipwright.layout/1"
    assert doc["fixtures"] and doc["params"]["gripper"] == 0.08
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "fixtures" in capsys.readouterr().out


def test_plan_bundled_drawn_stroke_image(tmp_path):
    out = tmp_path / "layout.json"
    assert main(["plan", f"{SHAPES}/drawn_stroke.png", "--scale", "0.001", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert 0.5 < doc["shape"]["length"] < 1.2
    assert sum(f["reason"] == "curvature" for f in doc["fixtures"]) >= 3


def test_sag_table_option_changes_the_layout(tmp_path):
    table = tmp_path / "sag.csv"
    # A cable ten times floppier than beam theory says: much shorter spans.
    table.write_text("span,sag\n0.05,0.0005\n0.1,0.008\n0.2,0.128\n")
    line = tmp_path / "line.csv"
    line.write_text("x,y\n0,0\n0.5,0\n1,0\n")
    out_beam, out_table = tmp_path / "beam.json", tmp_path / "table.json"
    assert main(["plan", str(line), "--out", str(out_beam)]) == 0
    assert main(["plan", str(line), "--sag-table", str(table), "--out", str(out_table)]) == 0
    beam = json.loads(out_beam.read_text())
    with_table = json.loads(out_table.read_text())
    assert len(with_table["fixtures"]) > len(beam["fixtures"])
    assert with_table["max_span"] <= 0.1


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--step", "0", "step must be in 1e-05..0.1 m, got 0"),
        ("--step", "1e-9", "step must be in 1e-05..0.1 m"),
        ("--step", "nan", "step must be finite"),
        ("--gripper", "-0.1", "gripper must be in 0.001..2 m"),
        ("--sag-limit", "0", "sag_limit must be in 1e-05..0.5 m"),
        ("--linear-density", "-1", "linear_density must be in 0.0001..20 kg/m"),
        ("--bending-stiffness", "0", "bending_stiffness must be in 1e-08..10000 N m^2"),
        ("--window", "0", "window must be an integer in 1..501 samples"),
        ("--window", "10000000", "window must be an integer in 1..501 samples"),
        ("--passes", "-1", "passes must be an integer in 0..50"),
        ("--passes", "100000", "passes must be an integer in 0..50"),
        ("--cost-threshold", "inf", "cost_threshold must be finite"),
        ("--scale", "0", "scale must be in 1e-06..100 m per unit"),
        ("--scale", "1e-12", "scale must be in 1e-06..100 m per unit"),
    ],
)
def test_invalid_options_exit_2_with_one_line_and_keep_old_output(
    tmp_path, capsys, option, value, message
):
    out = tmp_path / "layout.json"
    out.write_text("previous run")
    code = main(["plan", f"{SHAPES}/polyline.csv", "--out", str(out), option, value])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out.read_text() == "previous run"


def test_bad_shape_file_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "cross.csv"
    t = np.linspace(0, 1.8 * np.pi, 200)  # a figure eight, open, crossing at the origin
    np.savetxt(bad, np.c_[0.2 * np.sin(t), 0.1 * np.sin(2 * t)], delimiter=",")
    out, plot = tmp_path / "layout.json", tmp_path / "plot.png"
    code = main(["plan", str(bad), "--out", str(out), "--plot", str(plot)])
    err = capsys.readouterr().err
    assert code == 2 and "crosses itself" in err and "cross.csv" in err
    assert not out.exists() and not plot.exists()
    assert main(["plan", str(tmp_path / "missing.csv")]) == 2
    assert "missing.csv" in capsys.readouterr().err


def test_non_numeric_option_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", f"{SHAPES}/polyline.csv", "--window", "three"])
    assert exc.value.code == 2
    assert "invalid int value" in capsys.readouterr().err


def test_layout_plot_draws_a_routed_cable_in_red():
    layout = plan_fixtures(load_shape(f"{SHAPES}/polyline.csv"), PlanParams())
    cable = layout.points + [0.0, 0.01]  # a cable 1 cm off the shape

    def red_pixels(png: bytes) -> int:
        rgb = mpimg.imread(io.BytesIO(png))[..., :3]
        return int(np.sum((rgb[..., 0] > 0.7) & (rgb[..., 1] < 0.35) & (rgb[..., 2] < 0.35)))

    assert red_pixels(render_layout_png(layout, routed_xy=cable)) > red_pixels(
        render_layout_png(layout)) + 100


@pytest.mark.parametrize(
    ("name", "content", "options", "message"),
    [
        ("huge.csv", "x,y\n0,0\n1e300,0\n1e300,1e300\n", [], "within +-100 m, got 1e+300"),
        ("deep.svg", '<svg xmlns="http://www.w3.org/2000/svg">' + "<g>" * 5000
         + '<path d="M0 0 L10 0 L10 10"/>' + "</g>" * 5000 + "</svg>", [], "nested more than"),
        ("tiny.svg", '<svg xmlns="http://www.w3.org/2000/svg"><polyline points="0,0 1,0 1,1"/>'
         "</svg>", ["--scale", "1e-5"], "at least 0.001 m is needed"),
        ("long.csv", "x,y\n0,0\n90,0\n90,90\n", ["--step", "1e-4"], "at most 200000"),
        ("back_and_forth.csv", "0,0\n0,1\n0,0\n0,1e300\n", [], "within +-100 m, got 1e+300"),
    ],
)
def test_hostile_shapes_exit_2_with_one_line(  # noqa: PLR0917
    tmp_path, capsys, name, content, options, message
):
    path = tmp_path / name
    path.write_text(content)
    code = main(["plan", str(path), *options])
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err and name in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_the_beam_span_model_moves_supports_and_is_recorded(tmp_path, capsys):
    chord, beam = tmp_path / "chord.json", tmp_path / "beam.json"
    shape = f"{SHAPES}/drawn_stroke.png"
    assert main(["plan", shape, "--out", str(chord)]) == 0
    assert main(["plan", shape, "--span-model", "beam", "--out", str(beam)]) == 0
    assert "beam spans" in capsys.readouterr().out
    a, b = json.loads(chord.read_text()), json.loads(beam.read_text())
    assert a["params"]["span_model"] == "chord" and b["params"]["span_model"] == "beam"
    assert len(a["fixtures"]) == len(b["fixtures"])
    assert any(fa["position"] != fb["position"]
               for fa, fb in zip(a["fixtures"], b["fixtures"], strict=True))


def test_an_end_holder_is_planned_and_recorded(tmp_path, capsys):
    out = tmp_path / "held.json"
    shape = f"{SHAPES}/drawn_stroke.png"
    assert main(["plan", shape, "--span-model", "beam", "--end-holder", "--out", str(out)]) == 0
    assert "end holder AE at" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["params"]["end_holder"] is True and doc["end_holder"]["id"] == "AE"
    assert doc["shape"]["length"] - 0.08 - 1e-9 <= doc["end_holder"]["arc_length"]
    assert main(["plan", shape, "--span-model", "beam", "--start-on-rod", "--out", str(out)]) == 0
    assert "start holder A0 at" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["start_holder"]["id"] == "A0" and doc["end_holder"] is None
    assert 0.0 <= doc["start_holder"]["arc_length"] <= 0.08 + 1e-9
    assert main(["plan", shape, "--out", str(out)]) == 0
    assert json.loads(out.read_text())["start_holder"] is None


def test_unknown_method_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", f"{SHAPES}/polyline.csv", "--method", "best"])
    assert exc.value.code == 2
    assert "invalid choice: 'best'" in capsys.readouterr().err


def _modules_after(code: str) -> set[str]:
    """The modules a fresh interpreter has loaded after running ``code``."""
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415

    script = f"import sys\n{code}\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True, timeout=120)
    return set(out.stdout.splitlines()[-1].split())


HEAVY = {"scipy", "matplotlib", "cv2", "skimage", "mujoco", "viser", "pinocchio", "ompl"}


def test_help_imports_no_command_module():
    loaded = _modules_after(
        "from workbench.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass")
    assert not {m.split(".")[0] for m in loaded} & (HEAVY | {"numpy"})
    assert not any(m.startswith("core.commands.") for m in loaded)


def test_plan_on_a_csv_imports_only_the_planning_modules(tmp_path):
    shape = tmp_path / "s.csv"
    shape.write_text("x,y\n0,0\n0.2,0\n0.3,0.1\n0.3,0.3\n")
    loaded = _modules_after(f"from workbench.cli import main\nmain(['plan', r'{shape}'])")
    tops = {m.split(".")[0] for m in loaded}
    assert not tops & (HEAVY - {"scipy"})
    assert "scipy.signal" not in loaded and "core.commands.route" not in loaded


def test_route_help_imports_neither_the_cell_nor_the_planner():
    loaded = _modules_after(
        "from workbench.cli import main\ntry:\n    main(['route', '--help'])\n"
        "except SystemExit:\n    pass")
    assert not {m.split(".")[0] for m in loaded} & (HEAVY | {"numba", "trimesh"})
    assert "core.tasks.routing" not in loaded and "core.planning.planner" not in loaded


@pytest.mark.parametrize("field", ["count_on_rod", "count_search"])
def test_a_rod_count_switch_is_an_option_recorded_in_the_layout(tmp_path, field):
    out = tmp_path / "counted.json"
    shape = f"{SHAPES}/drawn_stroke.png"
    flag = "--" + field.replace("_", "-")
    assert main(["plan", shape, "--span-model", "beam", flag, "--out", str(out)]) == 0
    assert json.loads(out.read_text())["params"][field] is True
    assert main(["plan", shape, "--span-model", "beam", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["params"][field] is False
