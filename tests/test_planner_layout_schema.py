"""The strict layout schema: hostile documents refused with the JSON path, the published schema
is the generated one, and every layout the CLI writes validates."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from core.errors import InputError
from core.planning.layout import Layout
from core.planning.layout_schema import json_schema, json_schema_text
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from workbench.cli import main

SCHEMA_FILE = Path("docs/schema/layout.schema.json")
SHAPES = sorted(p for p in Path("assets/shapes").iterdir()
                if p.suffix in (".csv", ".json", ".svg", ".png"))


@pytest.fixture(scope="module")
def document() -> dict:
    layout = plan_fixtures(np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]]), PlanParams())
    return json.loads(layout.to_json())


def test_the_committed_schema_is_the_generated_one():
    assert SCHEMA_FILE.read_text() == json_schema_text(), (
        "regenerate: python -m core.planning.layout_schema > docs/schema/layout.schema.json")


def test_round_trip_keeps_everything(document):
    layout = Layout.from_dict(document)
    again = json.loads(layout.to_json())
    assert again == document
    assert "clip" not in document["fixtures"][0]  # omitted until a catalogue chooses one
    assert document["params"]["method"] == "optimal"


def _set(doc: dict, path: tuple, value) -> dict:
    out = copy.deepcopy(doc)
    target = out
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return out


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("converged",), "false", "Expected `bool`, got `str` - at `$.converged`"),
        (("fixtures", 0, "position"), [0.1, 0.2, 0.3], "at `$.fixtures[0].position`"),
        (("shape", "points", 1), [0.1, 0.2, 0.0], "at `$.shape.points[1]`"),
        (("warnings",), "abc", "at `$.warnings`"),
        (("fixtures", 0, "arc_length"), float("nan"), "at `$.fixtures[0].arc_length`"),
        (("curvature", "raw", 0), float("inf"), "at `$.curvature.raw[0]`"),
        (("fixtures", 0, "colour"), "red", "unknown field `colour` - at `$.fixtures[0]`"),
        (("extra",), 1, "unknown field `extra`"),
        (("params", "passes"), 100000, "at `$.params.passes`"),
        (("params", "step"), "0.005", "at `$.params.step`"),
        (("fixtures", 0, "reason"), "pretty", "at `$.fixtures[0].reason`"),
        (("fixtures", 0, "clip"), 7, "at `$.fixtures[0].clip`"),
        (("shape", "length"), KeyError, "missing required field `length` - at `$.shape`"),
        (("schema",), "clipwright.layout/2", "not a layout document"),
        (("curvature", "raw"), [1.0], "at `$.curvature.raw`"),
        (("fixtures", 0, "opening"), [0.0, 0.0], "opening must be non-zero"),
    ],
)
def test_hostile_documents_are_refused_naming_the_path(document, path, value, message):
    with pytest.raises(InputError, match="malformed layout|not a layout") as info:
        Layout.from_dict(_set(document, path, value))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_a_clip_part_number_loads_and_saves(document):
    doc = _set(document, ("fixtures", 0, "clip"), "RC-12")
    assert json.loads(Layout.from_dict(doc).to_json())["fixtures"][0]["clip"] == "RC-12"


def test_files_that_are_not_layouts_fail_in_one_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("[" * 100_000)
    with pytest.raises(InputError, match="bad.json"):
        Layout.load(bad)
    bad.write_text('{"schema": "clipwright.layout/1", "shape": NaN}')
    with pytest.raises(InputError, match="not valid JSON"):
        Layout.load(bad)
    with pytest.raises(InputError, match="no such layout file"):
        Layout.load(tmp_path / "missing.json")


def test_a_non_finite_layout_is_never_written(tmp_path):
    layout = plan_fixtures(np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]]))
    broken = Layout(layout.points, layout.length, layout.params, layout.curvature,
                    layout.fixtures, float("nan"), layout.converged, layout.max_span)
    with pytest.raises(InputError, match="shape_cost"):
        broken.save(tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize("method", ["optimal", "greedy"])
@pytest.mark.parametrize("path", SHAPES, ids=lambda p: p.name)
def test_every_layout_the_cli_writes_validates(tmp_path, path, method):
    out = tmp_path / "layout.json"
    scale = "1.0" if path.name == "route_demo.csv" else "0.001"
    assert main(["plan", str(path), "--out", str(out), "--method", method, "--scale", scale]) == 0
    layout = Layout.load(out)  # decodes through the struct: the validator we trust
    assert layout.params.method == method
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.validate(json.loads(out.read_text()), json_schema())
