"""`clipwright export`: the files read back with independent tools (ezdxf, pdfinfo, pdftoppm).

One export of the route demo's layout on A3, made once for the module through the command line.
"""

import csv
import io
import json
import math
import shutil
import subprocess

import ezdxf
import numpy as np
import pytest
from ezdxf import bbox

from core.cli import main
from core.clips.catalogue import load_catalogue
from core.planning.layout import Layout
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import cable_for

pytestmark = pytest.mark.slow
PT_PER_MM = 72 / 25.4
DPI = 254  # 10 px per mm
A3_LANDSCAPE_PT = (420 * PT_PER_MM, 297 * PT_PER_MM)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("export")
    shape = load_shape("assets/shapes/route_demo.csv")
    layout = plan_fixtures(shape, PlanParams(gripper=0.13))
    layout.save(root / "demo.json")
    out = root / "out"
    code = main(["export", str(root / "demo.json"), "--out-dir", str(out), "--paper", "A3",
                 "--session-name", "demo board"])
    assert code == 0
    return layout, out


def _rows(path):
    return list(csv.DictReader(io.StringIO(path.read_text())))


def _inserts(doc):
    return [e for e in doc.modelspace().query("INSERT")]


def test_dxf_passes_the_audit_in_millimetres_with_the_layers(exported):
    _, out = exported
    doc = ezdxf.readfile(out / "board.dxf")
    auditor = doc.audit()
    assert not auditor.has_errors, [str(e.message) for e in auditor.errors]
    assert doc.header["$INSUNITS"] == 4
    for layer in ("BOARD", "CABLE", "CLIPS", "HOLDERS", "DIMS", "TEXT"):
        assert doc.layers.has_entry(layer)
    board = doc.modelspace().query('LWPOLYLINE[layer=="BOARD"]')[0]
    assert board.closed
    np.testing.assert_allclose([p[:2] for p in board.get_points()],
                               [(0, 0), (700, 0), (700, 400), (0, 400)])  # BoardParams, mm
    assert len(doc.modelspace().query('DIMENSION[layer=="DIMS"]')) > 0


def test_block_inserts_sit_on_the_tables_mount_points(exported):
    layout, out = exported
    doc = ezdxf.readfile(out / "board.dxf")
    rows = {r["id"]: r for r in _rows(out / "fixtures.csv")}
    inserts = _inserts(doc)
    assert len(inserts) == len(rows) == len(layout.fixtures) + 2  # with A0 and AE
    for ref in inserts:
        fixture_id = ref.get_attrib_text("ID")
        row = rows[fixture_id]
        assert ref.dxf.name == row["part"]  # one block per clip type, named by the part
        assert ref.dxf.layer == ("HOLDERS" if fixture_id in ("A0", "AE") else "CLIPS")
        assert ref.dxf.insert.x == pytest.approx(float(row["mount_x_mm"]), abs=0.01)
        assert ref.dxf.insert.y == pytest.approx(float(row["mount_y_mm"]), abs=0.01)
        assert ref.dxf.rotation == pytest.approx(float(row["angle_deg"]), abs=0.01)


def test_mount_is_hold_plus_hold_depth_along_u(exported):
    layout, out = exported
    depth_mm = {c.part: c.hold_depth_m * 1e3 for c in load_catalogue().clips}
    rows = {r["id"]: r for r in _rows(out / "fixtures.csv")}
    for fx in layout.fixtures:
        row = rows[fx.id]
        u = np.asarray(fx.opening) / np.linalg.norm(fx.opening)
        hold = np.array([float(row["hold_x_mm"]), float(row["hold_y_mm"])])
        mount = np.array([float(row["mount_x_mm"]), float(row["mount_y_mm"])])
        np.testing.assert_allclose(hold, np.asarray(fx.position) * 1e3, atol=0.006)
        np.testing.assert_allclose(mount, hold + depth_mm[row["part"]] * u, atol=0.011)
        assert float(row["angle_deg"]) == pytest.approx(math.degrees(math.atan2(u[1], u[0])),
                                                        abs=0.006)
        assert row["reason"] == fx.reason


def test_bom_counts_match_the_drawing_and_the_cable_is_cut_to_length(exported):
    layout, out = exported
    doc = ezdxf.readfile(out / "board.dxf")
    rows = _rows(out / "bom.csv")
    assert list(rows[0]) == ["item", "part", "description", "quantity", "unit"]
    for layer in ("CLIPS", "HOLDERS"):
        drawn = {}
        for ref in doc.modelspace().query(f'INSERT[layer=="{layer}"]'):
            drawn[ref.dxf.name] = drawn.get(ref.dxf.name, 0) + 1
        word = "clip" if layer == "CLIPS" else "holder"
        listed = {r["part"]: int(r["quantity"]) for r in rows
                  if r["unit"] == "pcs" and r["description"].startswith(word)}
        assert listed == drawn
    cable = [r for r in rows if r["unit"] == "mm"]
    assert len(cable) == 1 and "4.0 mm" in cable[0]["description"]
    assert int(cable[0]["quantity"]) == round(cable_for(layout, RouteParams()).length_m * 1e3)
    assert int(cable[0]["quantity"]) > layout.length * 1e3  # head and tail on top


def _pdfinfo(path):
    text = subprocess.run(["pdfinfo", "-f", "1", "-l", "999", str(path)], check=True,
                          capture_output=True, text=True).stdout
    pages = int(next(line.split()[-1] for line in text.splitlines()
                     if line.startswith("Pages:")))
    sizes = [tuple(float(v) for v in line.split(":", 1)[1].split()[0:3:2])
             for line in text.splitlines() if line.startswith("Page") and "size:" in line]
    return pages, sizes


@pytest.mark.skipif(shutil.which("pdfinfo") is None, reason="poppler-utils not installed")
def test_pdf_is_a_cover_and_four_a3_landscape_tiles(exported):
    _, out = exported
    pages, sizes = _pdfinfo(out / "board.pdf")
    # The drawing spans about 760 x 530 mm (board 700 x 400 plus dimensions and the title
    # block); an A3 landscape page's area inside the margins is 400 x 267 mm: 2 x 2 tiles.
    assert pages == 5
    assert len(sizes) == 5
    for w, h in sizes:
        assert (w, h) == pytest.approx(A3_LANDSCAPE_PT, abs=0.05)


def _render(pdf, page, tmp_path):
    """Page ``page`` as an RGB array at 10 px/mm."""
    import matplotlib.image as mpimg

    stem = tmp_path / f"page{page}"
    subprocess.run(["pdftoppm", "-r", str(DPI), "-f", str(page), "-l", str(page), "-png",
                    "-singlefile", str(pdf), str(stem)], check=True)
    return mpimg.imread(f"{stem}.png")[..., :3]


def _runs(mask_row):
    """(start, length) of every run of True in a row."""
    padded = np.r_[False, mask_row, False].astype(int)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _black(image):
    return image.max(axis=2) < 0.35


def _row_at(image, y_mm):
    """Image row of a page height y [mm] from the page's bottom."""
    return int(round(image.shape[0] - y_mm * DPI / 25.4))


@pytest.mark.skipif(shutil.which("pdftoppm") is None, reason="poppler-utils not installed")
def test_scale_bar_is_100_mm_on_the_printed_page(exported, tmp_path):
    _, out = exported
    image = _render(out / "board.pdf", 2, tmp_path)
    assert image.shape[:2] == pytest.approx((2970, 4200), abs=1)  # A3 landscape, 10 px/mm
    row = _black(image)[_row_at(image, 10.25)]  # the bar is drawn 9 to 11.5 mm up
    start, length = max(_runs(row), key=lambda r: r[1])
    print(f"scale bar: {length / 10:.2f} mm from {start / 10:.2f} mm")
    assert length / 10 == pytest.approx(100.0, abs=0.3)
    assert start / 10 == pytest.approx(10.0, abs=0.3)


@pytest.mark.skipif(shutil.which("pdftoppm") is None, reason="poppler-utils not installed")
def test_tiles_rebuild_the_board_at_full_size(exported, tmp_path):
    """The board's left edge on the bottom-left tile and its right edge on the bottom-right
    tile, measured from the crop marks, put the board's 700 mm back together."""
    _, out = exported
    left, right = _render(out / "board.pdf", 4, tmp_path), _render(out / "board.pdf", 5, tmp_path)
    y_inside = _row_at(left, 200.0)  # a height inside the board on the lower tiles
    left_edge = _runs(_black(left)[y_inside])[0]
    right_edge = _runs(_black(right)[y_inside])[-1]
    # Crop marks: the vertical strokes below the area's bottom corners (15.5 mm up).
    def cut_lines(image):
        return [a + n / 2 for a, n in _runs(image[_row_at(image, 15.5)].max(axis=1) < 0.8)]

    left_cuts, right_cuts = cut_lines(left), cut_lines(right)
    assert len(left_cuts) == len(right_cuts) == 2
    width_px = ((left_cuts[1] - (left_edge[0] + left_edge[1] / 2))
                + ((right_edge[0] + right_edge[1] / 2) - right_cuts[0]))
    print(f"board rebuilt from two tiles: {width_px / 10:.2f} mm")
    assert width_px / 10 == pytest.approx(700.0, abs=0.5)


def test_round_trip_dxf_to_plan_gives_the_same_shape(exported, tmp_path):
    layout, out = exported
    again = tmp_path / "again.json"
    assert main(["plan", str(out / "board.dxf"), "--gripper", "0.13", "--out", str(again)]) == 0
    points = Layout.load(again).points
    assert points.shape == layout.points.shape
    print(f"round trip: largest deviation {np.abs(points - layout.points).max() * 1e3:.2g} mm")
    assert np.abs(points - layout.points).max() < 1e-4  # 0.1 mm


def test_dxf_covers_no_more_than_the_tiles(exported):
    _, out = exported
    doc = ezdxf.readfile(out / "board.dxf")
    box = bbox.extents(doc.modelspace())
    # The 2 x 2 tiles of 400 x 267 mm, centred on the drawing, hold everything drawn.
    assert box.size.x <= 800 and box.size.y <= 534


def test_session_document_exports_its_layout(exported, tmp_path, capsys):
    layout, _ = exported
    session = {"schema": "clipwright.session/2", "shape": {"points": [], "source": "drawn"},
               "params": layout.params.to_dict(), "layout": layout.to_dict(),
               "cable": {"radius_m": 0.002}, "clip": {}}
    path = tmp_path / "bench.json"
    path.write_text(json.dumps(session))
    assert main(["export", str(path), "--out-dir", str(tmp_path / "s")]) == 0
    assert "bench" in capsys.readouterr().out
    assert (tmp_path / "s" / "board.pdf").stat().st_size > 0
    assert len(_rows(tmp_path / "s" / "fixtures.csv")) == len(layout.fixtures) + 2
