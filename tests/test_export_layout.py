"""The Session panel's export (workbench.export): the files of `clipwright export`, plus a sheet."""

import csv
import io
import re

import ezdxf
import numpy as np
import pytest

from core.export.dxf_writer import drawing_extent_mm
from core.export.fixture_table import COLUMNS
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.sim.clip import ClipParams
from workbench.export import drawing_bytes, export_layout, fixture_table_csv

pytestmark = pytest.mark.slow
PT_PER_MM = 72 / 25.4


@pytest.fixture(scope="module")
def layout():
    x = np.linspace(0.05, 0.65, 200)
    return plan_fixtures(np.column_stack([x, 0.2 + 0.06 * np.sin(8 * x)]), PlanParams())


def test_export_writes_the_drawing_sheet_and_tables(tmp_path, layout):
    paths = export_layout(layout, tmp_path, "bench")
    assert [p.name for p in paths] == ["bench.dxf", "bench.pdf", "bench.svg", "bench_bom.csv",
                                       "bench_fixtures.csv"]
    doc = ezdxf.readfile(paths.dxf)
    assert not doc.audit().has_errors
    ids = sorted(ref.get_attrib_text("ID") for ref in doc.modelspace().query("INSERT"))
    assert ids == sorted(["A0", "AE", *(f.id for f in layout.fixtures)])
    assert paths.pdf.read_bytes().startswith(b"%PDF")
    rows = list(csv.reader(io.StringIO(fixture_table_csv(layout))))
    assert tuple(rows[0]) == COLUMNS and len(rows) == len(layout.fixtures) + 3  # A0, AE
    assert fixture_table_csv(layout) == paths.fixtures.read_text()


def test_svg_sheet_is_the_drawing_at_full_size(layout):
    svg = drawing_bytes(layout, "svg").decode()
    width, height = (float(v) for v in re.search(
        r'<svg[^>]*width="([\d.]+)pt" height="([\d.]+)pt"', svg).groups())
    x0, y0, x1, y1 = drawing_extent_mm(_job(layout))
    assert width == pytest.approx((x1 - x0) * PT_PER_MM, abs=0.01)
    assert height == pytest.approx((y1 - y0) * PT_PER_MM, abs=0.01)
    with pytest.raises(ValueError, match="pdf, svg or dxf"):
        drawing_bytes(layout, "png")


def test_the_sessions_clip_goes_into_the_table(layout):
    rows = list(csv.DictReader(io.StringIO(fixture_table_csv(layout, clip=ClipParams()))))
    assert {r["part"] for r in rows} == {"CW-SC20-4"}  # the 2 cm clip's catalogue part
    fx = layout.fixtures[0]
    row = next(r for r in rows if r["id"] == fx.id)
    mount = np.array([float(row["mount_x_mm"]), float(row["mount_y_mm"])])
    # The 20 mm seat holds the cable (1.5 + 20) / 2 = 10.75 mm behind the mouth.
    np.testing.assert_allclose(mount, (fx.position + 0.01075 * fx.opening) * 1e3, atol=0.011)


def _job(layout):
    from core.export.document import source_from_layout
    from core.export.job import build_job

    return build_job(source_from_layout(layout, "layout"))
