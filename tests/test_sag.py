"""Sag models: beam theory known values and the measured table."""

import json

import numpy as np
import pytest

from core.errors import InputError
from core.planning.params import GRAVITY_M_S2
from core.planning.sag import BeamSag, TableSag, load_sag_table


def test_beam_sag_formula_and_inverse():
    beam = BeamSag(0.03, 6e-4)
    q = 0.03 * GRAVITY_M_S2
    assert float(beam.sag(0.2)) == pytest.approx(q * 0.2**4 / (384 * 6e-4))
    d_max = beam.max_span(0.005)
    assert float(beam.sag(d_max)) == pytest.approx(0.005, rel=1e-12)
    assert d_max == pytest.approx(0.2501, abs=1e-3)


def test_table_interpolates_monotonically_and_inverts():
    rows = ((0.1, 0.0002), (0.2, 0.002), (0.3, 0.009), (0.4, 0.03))
    table = TableSag(rows)
    spans = np.linspace(0.05, 0.6, 200)
    sags = table.sag(spans)
    assert np.all(np.diff(sags) >= 0)
    for span, sag in rows:
        assert float(table.sag(span)) == pytest.approx(sag)
    d = table.max_span(0.005)
    assert 0.2 < d < 0.3
    assert float(table.sag(d)) == pytest.approx(0.005, rel=1e-6)
    # Beyond the table: d^4 growth anchored at the last row.
    assert float(table.sag(0.8)) == pytest.approx(0.03 * 16)


def test_table_rejects_decreasing_sag():
    with pytest.raises(InputError, match="must not decrease"):
        TableSag(((0.1, 0.01), (0.2, 0.005)))


def test_load_sag_table_from_calibrate_json_and_csv(tmp_path):
    doc = {"cable": {}, "spans": [{"span": 0.1, "sag": 0.001, "beam_theory": 0.001},
                                  {"span": 0.2, "sag": 0.004, "beam_theory": 0.004}]}
    (tmp_path / "sag.json").write_text(json.dumps(doc))
    assert load_sag_table(tmp_path / "sag.json") == ((0.1, 0.001), (0.2, 0.004))
    (tmp_path / "sag.csv").write_text("span,sag\n0.1,0.001\n0.2,0.004\n")
    assert load_sag_table(tmp_path / "sag.csv") == ((0.1, 0.001), (0.2, 0.004))
    (tmp_path / "bad.csv").write_text("span,sag\n0.1,abc\n")
    with pytest.raises(InputError, match="bad.csv"):
        load_sag_table(tmp_path / "bad.csv")
    with pytest.raises(InputError, match="no such"):
        load_sag_table(tmp_path / "missing.csv")
