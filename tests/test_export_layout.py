"""Exports for line engineers: fixture CSV and the SVG/PDF board drawing."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from workbench.export import CSV_HEADER, export_layout, fixture_table_csv, opening_angle_deg


@pytest.fixture(scope="module")
def layout():
    x = np.linspace(0.05, 0.65, 200)
    return plan_fixtures(np.column_stack([x, 0.2 + 0.06 * np.sin(8 * x)]), PlanParams())


@pytest.mark.parametrize(
    ("u", "deg"), [((1, 0), 0.0), ((0, 1), 90.0), ((-1, 0), 180.0), ((0, -1), -90.0)]
)
def test_opening_angle(u, deg):
    assert opening_angle_deg(u) == pytest.approx(deg)


def test_csv_has_one_row_per_fixture_with_its_values(layout):
    rows = list(csv.reader(io.StringIO(fixture_table_csv(layout))))
    assert tuple(rows[0]) == CSV_HEADER
    assert len(rows) == len(layout.fixtures) + 1
    for row, fx in zip(rows[1:], layout.fixtures, strict=True):
        assert row[0] == fx.id and row[4] == fx.reason
        assert float(row[1]) == pytest.approx(fx.position[0], abs=1e-4)
        assert float(row[2]) == pytest.approx(fx.position[1], abs=1e-4)
        assert float(row[3]) == pytest.approx(opening_angle_deg(fx.opening), abs=0.05)


def test_drawings_name_every_fixture_and_the_board_size(tmp_path, layout):
    paths = export_layout(layout, tmp_path, "board")
    svg = paths.svg.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    assert paths.pdf.read_bytes().startswith(b"%PDF")
    for fx in layout.fixtures:
        assert f">{fx.id}" in svg  # a text element per fixture label
    assert "700 mm" in svg and "400 mm" in svg
    assert paths.csv.read_text().count("\n") == len(layout.fixtures) + 1
