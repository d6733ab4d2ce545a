"""`clipwright export` refuses a malformed document in one line naming the field, exit 2."""

import json
import re

import numpy as np
import pytest

from core.cli import main
from core.export.tiles import tile_grid
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures


@pytest.fixture(scope="module")
def document():
    x = np.linspace(0.05, 0.65, 200)
    layout = plan_fixtures(np.column_stack([x, 0.2 + 0.06 * np.sin(8 * x)]), PlanParams())
    return layout.to_dict()


@pytest.mark.parametrize("case", [
    (("fixtures", 1, "position", 0), "left", r"`\$.fixtures\[1\].position\[0\]`"),
    (("fixtures", 0, "reason"), "because", r"`\$.fixtures\[0\].reason`"),
    (("shape", "points", 3), [0.1], r"`\$.shape.points\[3\]`"),
    (("shape_cost",), "low", r"`\$.shape_cost`"),
    (("fixtures", 0, "clip"), 7, r"`\$.fixtures\[0\].clip`"),
])
def test_wrong_types_are_refused_naming_the_field(tmp_path, capsys, document, case):
    path, value, field = case
    doc = json.loads(json.dumps(document))
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    source = tmp_path / "layout.json"
    source.write_text(json.dumps(doc))
    out = tmp_path / "out"
    assert main(["export", str(source), "--out-dir", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("clipwright export: error: ")
    assert str(source) in err
    assert re.search(field, err), err
    assert not out.exists()  # nothing written


def test_a_session_without_a_layout_and_a_missing_file(tmp_path, capsys):
    session = tmp_path / "empty.json"
    session.write_text(json.dumps({"schema": "clipwright.session/2", "layout": None}))
    assert main(["export", str(session), "--out-dir", str(tmp_path / "o")]) == 2
    assert "`$.layout` is null" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "none.json"), "--out-dir", str(tmp_path / "o")]) == 2
    assert "no such layout or session file" in capsys.readouterr().err


def test_unknown_paper_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as code:
        main(["export", "x.json", "--out-dir", str(tmp_path), "--paper", "A5"])
    assert code.value.code == 2
    assert "invalid choice: 'A5'" in capsys.readouterr().err


@pytest.mark.parametrize(("extent", "paper", "pages", "grid"), [
    # A4 portrait's area is 190 x 267 mm, landscape 277 x 180 mm (10 mm margins, 20 at the
    # bottom): 760 x 530 mm needs 4 x 2 portrait (8) rather than 3 x 3 landscape (9).
    ((-40, -110, 720, 420), "A4", 8, (210.0, 297.0)),
    # A3 landscape's area is 400 x 267 mm: 2 x 2; portrait 277 x 390 mm would need 3 x 2.
    ((-40, -110, 720, 420), "A3", 4, (420.0, 297.0)),
    # A drawing that fits one A4 landscape area exactly.
    ((0, 0, 277, 180), "A4", 1, (297.0, 210.0)),
])
def test_tile_count_and_orientation(extent, paper, pages, grid):
    tiles = tile_grid(extent, paper)
    assert tiles.count == pages and tiles.page_mm == grid
    x0, y0, _, _ = tiles.window_mm(tiles.rows - 1, 0)
    _, _, x1, y1 = tiles.window_mm(0, tiles.columns - 1)
    assert x0 <= extent[0] and y0 <= extent[1] and x1 >= extent[2] and y1 >= extent[3]
