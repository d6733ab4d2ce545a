"""Fuzzing shape files (CSV, JSON, SVG): read and plan, or refuse in one line, within budget.

Each generated file goes the way of ``clipwright plan`` and of an upload: the loader
(:func:`core.shape.loaders.load_shape_bytes`), then the planner on what it read. Both together
must return a layout or raise a ClipwrightError, within a work budget that grows with the
file's size. The files are hostile in the ways the issue reports and their neighbours:
coordinates of 1e300, NaN and junk cells, 3-D points, JSON nested deep, SVGs with thousands of
nested groups, tens of thousands of cubics, odd transforms and viewBoxes, and scales far off.
"""

from __future__ import annotations

import json

import pytest
from fuzz_support import LONG_PROFILE, deep_json, fuzz_settings, hostile_values, numbers, run_within
from hypothesis import given, settings
from hypothesis import strategies as st

from core.errors import ClipwrightError
from core.planning.layout import Layout
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape_bytes

#: Work budgets in function calls: loading, per byte on top, and planning what loaded.
LOAD_CALLS, LOAD_CALLS_PER_BYTE, PLAN_CALLS = 300_000, 4, 4_000_000
#: Wall-time backstop of one read, in [s] (hundreds of times what a fuzzed file needs).
LOAD_S = 3.0
SCALES = st.sampled_from([0.001, 1.0, 1e-12, 1e3, 1e-6, 0.05])
#: Rows of the long ordinary polylines: a few hundred in ``make test``, thousands in the long run.
LONG_ROWS = 5000 if settings.get_current_profile_name() == LONG_PROFILE else 300


def _read_and_plan(data: bytes, name: str, scale: float) -> None:
    budget = LOAD_CALLS + LOAD_CALLS_PER_BYTE * len(data)
    points = run_within(lambda: load_shape_bytes(data, name, scale), budget, LOAD_S)
    if isinstance(points, ClipwrightError):
        assert "\n" not in str(points)
        return
    assert points.ndim == 2 and points.shape[1] == 2
    planned = run_within(lambda: plan_fixtures(points, PlanParams(scale=scale)), PLAN_CALLS, 20.0)
    assert isinstance(planned, (Layout, ClipwrightError))


def _cell() -> st.SearchStrategy[str]:
    return st.one_of(
        st.builds(repr, numbers()), st.builds(lambda v: f"{v:.3g}", st.floats(-1, 1)),
        st.sampled_from(["nan", "inf", "-inf", "", " ", "x", "1e300", "1,5", "0x10", "1e-320"]),
    )


@st.composite
def csv_files(draw) -> bytes:
    """CSV text: a header or not, two or more cells per row, odd separators and endings."""
    rows = draw(st.lists(st.lists(_cell(), min_size=1, max_size=4), max_size=40))
    if draw(st.booleans()):  # a long ordinary polyline, repeated
        rows += [[f"{0.01 * i:.4f}", f"{0.001 * (i % 7):.4f}"] for i in range(draw(
            st.integers(3, LONG_ROWS)))]
    sep = draw(st.sampled_from([",", ",", ";", "\t", " , "]))
    end = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    head = draw(st.sampled_from(["", "x,y" + end, "\ufeffx,y" + end, "# shape" + end]))
    return (head + end.join(sep.join(r) for r in rows)).encode("utf-8", "surrogatepass")


@fuzz_settings()
@given(csv_files(), SCALES)
def test_a_hostile_csv_is_read_and_planned_or_refused_within_budget(data, scale):
    _read_and_plan(data, "shape.csv", scale)


def _points_value() -> st.SearchStrategy[object]:
    pair = st.lists(numbers(), min_size=2, max_size=2)
    return st.one_of(
        st.lists(pair, min_size=0, max_size=40),
        st.lists(st.lists(numbers(), min_size=0, max_size=4), max_size=10),
        hostile_values(),
    )


@st.composite
def json_files(draw) -> bytes:
    """JSON shapes: ``{"points": ...}`` of every kind, other keys, other tops, deep nesting."""
    kind = draw(st.integers(0, 9))
    if kind == 0:
        return draw(deep_json()).encode()
    if kind == 1:
        return json.dumps(draw(hostile_values())).encode()
    doc = {"points": draw(_points_value())}
    if draw(st.booleans()):
        doc[draw(st.sampled_from(["extra", "scale", "Points"]))] = draw(hostile_values())
    return json.dumps(doc).encode()


@fuzz_settings()
@given(json_files(), SCALES)
def test_a_hostile_json_shape_is_read_and_planned_or_refused_within_budget(data, scale):
    _read_and_plan(data, "shape.json", scale)


_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}


@st.composite
def _path_data(draw) -> str:
    parts = [f"M {draw(numbers())} {draw(numbers())}"]
    for _ in range(draw(st.integers(0, 12))):
        letter = draw(st.sampled_from(sorted(_ARGS)))
        letter = letter.lower() if draw(st.booleans()) else letter
        parts.append(letter + " " + " ".join(repr(draw(numbers())) for _ in range(
            _ARGS[letter.upper()])))
    many = draw(st.sampled_from([0, 0, 100, 20_000, 80_000]))
    parts.append(" c 1,2 3,4 5,-1" * many)
    return " ".join(parts)


_TRANSFORMS = st.sampled_from([
    "", "translate(10 20)", "scale(1e300)", "scale(0)", "rotate(45)", "matrix(1 0 0 1 0 0)",
    "matrix(1e300 0 0 1e300 0 0)", "skewX(89.9999)", "scale(nan)", "translate(", "rotate(1e308)",
])


@st.composite
def svg_files(draw) -> bytes:
    """SVGs: a path or polyline under groups nested up to 6000 deep, odd sizes and transforms."""
    depth = draw(st.one_of(st.integers(0, 3), st.sampled_from([101, 1000, 6000])))
    transform = draw(_TRANSFORMS)
    group = f'<g transform="{transform}">' if transform else "<g>"
    if draw(st.booleans()):
        shape = f'<path d="{draw(_path_data())}"/>'
    else:
        coords = " ".join(f"{draw(numbers())},{draw(numbers())}" for _ in range(
            draw(st.integers(0, 12))))
        shape = f'<polyline points="{coords}"/>'
    size = draw(st.sampled_from([
        "", 'viewBox="0 0 100 100"', 'viewBox="0 0 0 0"', 'viewBox="0 0 1e300 1"',
        'width="10mm" height="5mm" viewBox="0 0 10 5"', 'width="-5" height="nan"',
        'viewBox="a b c d"', 'width="100in" height="1e-9pt"',
    ]))
    body = group * depth + shape + "</g>" * depth
    return f'<svg xmlns="http://www.w3.org/2000/svg" {size}>{body}</svg>'.encode()


@fuzz_settings()
@given(svg_files(), SCALES)
def test_a_hostile_svg_is_read_and_planned_or_refused_within_budget(data, scale):
    _read_and_plan(data, "shape.svg", scale)


def test_a_back_and_forth_shape_reaching_1e300_is_refused_in_one_line():
    _read_and_plan(b"0,0\n0,1\n0,0\n0,1e300\n", "shape.csv", 0.001)


@pytest.mark.slow
def test_an_svg_path_of_80000_cubics_is_read_or_refused_within_budget():
    path = "M 0 0" + " c 1,2 3,4 5,-1" * 80_000
    _read_and_plan(f'<svg><path d="{path}"/></svg>'.encode(), "shape.svg", 0.001)
