"""Planner bounds: one table, enforced by PlanParams and the shape check, with the range said."""

import re

import numpy as np
import pytest

from core.errors import ParameterError, ShapeError
from core.planning.params import BOUNDS, MAX_SAMPLES, PlanParams, check_shape_bounds

FIELDS = ("step", "window", "passes", "gripper", "sag_limit", "linear_density",
          "bending_stiffness", "cost_threshold", "scale")


@pytest.mark.parametrize("name", FIELDS)
def test_every_parameter_accepts_its_ends_and_refuses_beyond(name):
    bound = BOUNDS[name]
    for value in (bound.lo, bound.hi):
        assert getattr(PlanParams(**{name: value}), name) == value
    for value in (bound.lo - max(1.0, abs(bound.lo)), bound.hi * 2 + 1):
        with pytest.raises(ParameterError, match=rf"{name} must be .*{re.escape(bound.text())}"):
            PlanParams(**{name: value})


def test_integers_stay_integers_and_booleans_are_refused():
    assert PlanParams(passes=3.0).passes == 3 and isinstance(PlanParams(passes=3.0).passes, int)
    with pytest.raises(ParameterError, match="window must be an integer in 1..501 samples"):
        PlanParams(window=2.5)
    with pytest.raises(ParameterError, match="gripper must be a number"):
        PlanParams(gripper=True)
    with pytest.raises(ParameterError, match="step must be a number"):
        PlanParams.from_dict({"step": "0.005"})


def test_from_dict_refuses_unknown_keys_and_bad_tables():
    with pytest.raises(ParameterError, match="unknown plan parameters"):
        PlanParams.from_dict({"stepp": 0.01})
    with pytest.raises(ParameterError, match="sag_table"):
        PlanParams.from_dict({"sag_table": "abc"})
    with pytest.raises(ParameterError, match="sag_table needs 2..1000 rows"):
        PlanParams(sag_table=((0.1, 0.001),))
    with pytest.raises(ParameterError, match="sag_table_span must be in"):
        PlanParams(sag_table=((0.1, 0.001), (1e9, 0.01)))


def test_method_is_recorded_and_checked():
    assert PlanParams(method="greedy").to_dict()["method"] == "greedy"
    with pytest.raises(ParameterError, match="method must be one of"):
        PlanParams(method="best")


def test_shape_bounds_are_checked_before_the_work():
    check_shape_bounds(np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]]), 0.005)
    with pytest.raises(ShapeError, match=r"within \+-100 m, got 1e\+300"):
        check_shape_bounds(np.array([[0.0, 0.0], [1e300, 0.0], [1e300, 1.0]]), 0.005)
    with pytest.raises(ShapeError, match="spans 8e-11 m; at least 0.001 m"):
        check_shape_bounds(np.array([[0.0, 0.0], [8e-11, 0.0], [8e-11, 4e-11]]), 0.005)
    with pytest.raises(ShapeError, match=f"at most {MAX_SAMPLES}"):
        check_shape_bounds(np.array([[0.0, 0.0], [50.0, 0.0], [50.0, 50.0]]), 1e-4)
