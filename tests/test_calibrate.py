import argparse
import json

import pytest

from core.commands import calibrate as calibrate_command
from core.errors import ParameterError
from core.sim.cable import CableParams
from core.sim.calibrate import SagCalibration, SagRow, beam_sag_m, calibrate_sag


def test_beam_theory_is_q_d4_over_384_ei():
    cable = CableParams()
    q = 0.03 * 9.81
    assert beam_sag_m(cable, 0.2) == pytest.approx(q * 0.2**4 / (384 * 6e-4), rel=1e-9)


@pytest.mark.slow
def test_simulated_sag_is_within_15_percent_of_clamped_beam_theory_where_sag_is_small():
    cable = CableParams()
    calibration = calibrate_sag(cable, (0.1, 0.2, 0.3, 0.4))
    sags = [r.sag_m for r in calibration.rows]
    assert sags == sorted(sags)
    for row in calibration.rows:
        assert row.sag_m < 0.1 * row.span_m
        assert row.sag_m == pytest.approx(row.beam_theory_m, rel=0.15), row


@pytest.mark.slow
def test_a_stiffer_cable_sags_less_in_proportion_to_ei():
    soft = calibrate_sag(CableParams(), (0.3,)).rows[0].sag_m
    stiff = calibrate_sag(CableParams().replace(young_Pa=2 * CableParams().young_Pa), (0.3,))
    assert stiff.rows[0].sag_m == pytest.approx(soft / 2, rel=0.05)


def test_spans_too_short_or_not_positive_are_rejected():
    with pytest.raises(ParameterError, match="too short"):
        calibrate_sag(CableParams(), (0.02,))
    with pytest.raises(ParameterError, match="span must be > 0"):
        calibrate_sag(CableParams(), (-0.2,))
    with pytest.raises(ParameterError, match="at least one span"):
        calibrate_sag(CableParams(), ())


def test_json_document_has_exactly_the_planner_schema(tmp_path):
    cable = CableParams()
    calibration = SagCalibration(cable, (SagRow(0.2, 0.0019, 0.0020), SagRow(0.3, 0.009, 0.01)))
    path = calibration.write_json(tmp_path / "out" / "sag.json")
    data = json.loads(path.read_text())
    assert data == {
        "cable": {
            "linear_density": 0.03,
            "bending_stiffness": pytest.approx(6e-4),
            "radius": 0.002,
            "young": cable.young_Pa,
        },
        "spans": [
            {"span": 0.2, "sag": 0.0019, "beam_theory": 0.0020},
            {"span": 0.3, "sag": 0.009, "beam_theory": 0.01},
        ],
    }
    assert list(tmp_path.joinpath("out").iterdir()) == [path]


@pytest.mark.slow
def test_calibrate_command_writes_a_table_the_planner_reads(tmp_path, capsys):
    from core.planning.sag import load_sag_table

    parser = argparse.ArgumentParser()
    calibrate_command.add_arguments(parser)
    out = tmp_path / "sag.json"
    args = parser.parse_args(["--spans", "0.15", "0.25", "--out", str(out)])
    assert calibrate_command.run(args) == 0
    table = load_sag_table(out)
    assert [span for span, _ in table] == [0.15, 0.25]
    assert table[0][1] < table[1][1]
    assert "sag/beam" in capsys.readouterr().out


def test_calibrate_command_rejects_a_bad_cable_before_simulating():
    parser = argparse.ArgumentParser()
    calibrate_command.add_arguments(parser)
    with pytest.raises(ParameterError, match="radius_m must be > 0"):
        calibrate_command.run(parser.parse_args(["--radius", "0"]))
