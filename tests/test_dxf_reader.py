"""`clipwright plan` reads DXF: the open path on the cable's layer, in $INSUNITS, to metres."""

import io

import ezdxf
import numpy as np
import pytest
from ezdxf import units

from core.errors import ShapeError
from core.shape.loaders import load_shape, load_shape_bytes

ZIGZAG_MM = [(10.0, 20.0), (110.0, 60.0), (210.0, 20.0), (310.0, 60.0)]


def _dxf(build, insunits=units.MM) -> bytes:
    doc = ezdxf.new("R2010")
    doc.units = insunits
    build(doc.modelspace(), doc)
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode()


def _board_and_cable(msp, doc, cable_layer="CABLE"):
    doc.layers.add("BOARD")
    doc.layers.add(cable_layer)
    # A closed outline first: it must never be taken for the path.
    msp.add_lwpolyline([(0, 0), (700, 0), (700, 400), (0, 400)], close=True,
                       dxfattribs={"layer": "BOARD"})
    msp.add_lwpolyline(ZIGZAG_MM, dxfattribs={"layer": cable_layer})


def test_cable_layer_in_millimetres_becomes_metres():
    points = load_shape_bytes(_dxf(_board_and_cable), "board.dxf")
    np.testing.assert_allclose(points, np.array(ZIGZAG_MM) / 1000.0, atol=1e-12)


def test_inches_are_converted():
    points = load_shape_bytes(_dxf(_board_and_cable, insunits=units.IN), "board.dxf")
    np.testing.assert_allclose(points, np.array(ZIGZAG_MM) * 0.0254, atol=1e-12)


def test_unitless_drawing_takes_the_scale():
    points = load_shape_bytes(_dxf(_board_and_cable, insunits=0), "board.dxf", scale=0.002)
    np.testing.assert_allclose(points, np.array(ZIGZAG_MM) * 0.002, atol=1e-12)


def test_layer_option_and_the_first_open_curve_without_cable_layer():
    def two_paths(msp, doc):
        msp.add_lwpolyline([(0, 0), (50, 0), (50, 50), (0, 50)], close=True)
        msp.add_lwpolyline(ZIGZAG_MM, dxfattribs={"layer": "WIRE_A"})
        msp.add_lwpolyline([(0, 300), (100, 330), (200, 300)], dxfattribs={"layer": "WIRE_B"})

    data = _dxf(two_paths)
    first = load_shape_bytes(data, "two.dxf")
    np.testing.assert_allclose(first, np.array(ZIGZAG_MM) / 1000.0)
    second = load_shape_bytes(data, "two.dxf", layer="wire_b")  # layer names ignore case
    np.testing.assert_allclose(second, np.array([(0, 300), (100, 330), (200, 300)]) / 1000.0)
    with pytest.raises(ShapeError, match="no open .* on layer 'BOARD'; layers with an open "
                                         "curve: WIRE_A, WIRE_B"):
        load_shape_bytes(data, "two.dxf", layer="BOARD")


def test_closed_outlines_are_never_the_path():
    def outlines(msp, doc):
        msp.add_lwpolyline([(0, 0), (700, 0), (700, 400), (0, 400)], close=True)
        # Closed by its points rather than its flag, on the cable's layer.
        msp.add_lwpolyline([(10, 10), (100, 10), (100, 100), (10, 10)],
                           dxfattribs={"layer": "CABLE"})

    with pytest.raises(ShapeError, match="closed outlines are never the path"):
        load_shape_bytes(_dxf(outlines), "outlines.dxf")


def test_spline_and_polyline_paths():
    fit = [(0, 0), (100, 80), (200, 0), (300, 80)]

    def spline(msp, doc):
        msp.add_spline(fit, dxfattribs={"layer": "CABLE"})

    points = load_shape_bytes(_dxf(spline), "spline.dxf")
    np.testing.assert_allclose(points[0], (0.0, 0.0), atol=1e-9)
    np.testing.assert_allclose(points[-1], (0.3, 0.08), atol=1e-9)
    for x, y in fit[1:-1]:  # the spline passes through its fit points
        assert np.min(np.linalg.norm(points - np.array([x, y]) / 1000.0, axis=1)) < 2e-5

    def polyline(msp, doc):
        msp.add_polyline2d(ZIGZAG_MM, dxfattribs={"layer": "CABLE"})

    np.testing.assert_allclose(load_shape_bytes(_dxf(polyline), "poly.dxf"),
                               np.array(ZIGZAG_MM) / 1000.0)


def test_bulge_arc_is_flattened_onto_the_arc():
    def arc(msp, doc):
        # A half circle of radius 50 mm from (0, 0) to (100, 0): bulge 1.
        msp.add_lwpolyline([(0, 0, 0, 0, 1.0), (100, 0)], format="xyseb",
                           dxfattribs={"layer": "CABLE"})

    points = load_shape_bytes(_dxf(arc), "arc.dxf")
    radius = np.linalg.norm(points - np.array([0.05, 0.0]), axis=1)
    np.testing.assert_allclose(radius, 0.05, atol=2e-5)
    assert len(points) > 20


def test_not_a_dxf_file_is_one_line(tmp_path):
    path = tmp_path / "junk.dxf"
    path.write_text("this is not a drawing\n")
    with pytest.raises(ShapeError, match=r"junk.dxf: ") as error:
        load_shape(path)
    assert "\n" not in str(error.value)
