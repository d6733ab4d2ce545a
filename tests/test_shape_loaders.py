"""Reading desired shapes from CSV, JSON, SVG and PNG/JPEG files, and rejecting bad ones."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from core.errors import ParameterError, ShapeError
from core.shape.loaders import FORMATS, load_shape, load_shape_bytes

ASSETS = Path(__file__).resolve().parents[1] / "assets" / "shapes"
SHIFT = 4


def write(tmp_path: Path, name: str, content: str | bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def png_bytes(image: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", image)
    assert ok
    return buf.tobytes()


def stroke_image(curve_px: np.ndarray, shape=(600, 1000), thickness: int = 5) -> np.ndarray:
    """A dark stroke on a light grey page, (col, row) curve in [px]."""
    image = np.full(shape, 230, np.uint8)
    fixed = np.round(curve_px * (1 << SHIFT)).astype(np.int32)
    cv2.polylines(image, [fixed], False, 30, thickness=thickness, shift=SHIFT)
    return image


def wave_px(width: int = 1000, height: int = 600) -> np.ndarray:
    t = np.linspace(0.0, 1.0, 3000)
    return np.column_stack(
        [0.1 * width + 0.8 * width * t, 0.5 * height + 0.3 * height * np.sin(3 * np.pi * t)]
    )


def expect_error(path: Path, *problems: str, scale: float = 0.001) -> str:
    with pytest.raises(ShapeError) as info:
        load_shape(path, scale=scale)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    assert "\n" not in message
    for problem in problems:
        assert problem in message, message
    return message


# --- CSV and JSON -----------------------------------------------------------------------------


@pytest.mark.parametrize("header", ["", "x,y\n", "x_m, y_m\n"])
def test_csv_with_and_without_header(tmp_path, header):
    path = write(tmp_path, "s.csv", header + "0,0\n0.1, 0.0\n\n0.2,0.05\n")
    assert load_shape(path).tolist() == [[0.0, 0.0], [0.1, 0.0], [0.2, 0.05]]


def test_csv_scale_does_not_apply_to_metres(tmp_path):
    path = write(tmp_path, "s.csv", "0,0\n1,0\n1,1\n")
    assert load_shape(path, scale=0.5).tolist() == [[0, 0], [1, 0], [1, 1]]


def test_json_points(tmp_path):
    path = write(tmp_path, "s.json", json.dumps({"points": [[0, 0], [0.3, 0.1], [0.5, 0.0]]}))
    assert load_shape(path).tolist() == [[0.0, 0.0], [0.3, 0.1], [0.5, 0.0]]


@pytest.mark.parametrize(
    ("name", "content", "problems"),
    [
        ("s.csv", "", ["empty"]),
        ("s.csv", "  \n\n", ["empty"]),
        ("s.json", "", ["empty"]),
        ("s.csv", "x,y\n", ["no points"]),
        ("s.csv", "0,0\n0.1,abc\n0.2,0\n", ["line 2", "non-numeric", "abc"]),
        ("s.csv", "0,0\n0.1,0,7\n0.2,0\n", ["line 2", "expected 2"]),
        ("s.csv", "0,0\nnan,0\n0.2,0\n", ["not finite"]),
        ("s.csv", "0,0\n0.1,inf\n0.2,0\n", ["not finite"]),
        ("s.csv", "0,0\n0.1,0\n", ["2 distinct points", "at least 3"]),
        ("s.csv", "0.1,0.1\n0.1,0.1\n0.1,0.1\n", ["zero length"]),
        ("s.csv", "0,0\n1,1\n1,0\n0,1\n", ["crosses itself near (0.5, 0.5) m"]),
        ("s.csv", "0,0\n1,0\n1,1\n0,0\n", ["closed"]),
        ("s.json", '{"points": [[0,0],[1,"a"],[2,0]]}', ["point 2", "non-numeric"]),
        ("s.json", '{"points": [[0,0],[1],[2,0]]}', ["point 2", "[x, y] pair"]),
        ("s.json", '{"points": [[0,0],[1,0],', ["not valid JSON", "line 1"]),
        ("s.json", "[[0,0],[1,0],[2,1]]", ['{"points"']),
        ("s.json", '{"points": [[0,0],[NaN,0],[2,1]]}', ["not finite"]),
        ("s.json", '{"points": [[0,0],[1,1]]}', ["2 distinct points"]),
        ("s.json", '{"points": []}', ["no points"]),
        ("s.txt", "0,0\n1,0\n2,1\n", ["unknown shape format", ".txt", ".csv", ".svg", ".png"]),
        ("s", "0,0\n1,0\n2,1\n", ["unknown shape format", "no extension"]),
        ("s.csv", b"\xff\xfe0,0\n", ["not UTF-8"]),
    ],
)
def test_bad_text_inputs_get_one_line_errors(tmp_path, name, content, problems):
    expect_error(write(tmp_path, name, content), *problems)


def test_deeply_nested_json(tmp_path):
    expect_error(write(tmp_path, "deep.json", "[" * 100_000 + "]" * 100_000), "nested too deeply")


def test_missing_file_and_directory(tmp_path):
    expect_error(tmp_path / "nothing.csv", "no such file")
    (tmp_path / "dir.csv").mkdir()
    expect_error(tmp_path / "dir.csv", "directory")


def test_too_many_points_in_csv_is_rejected_before_parsing(tmp_path):
    rows = "0,0\n" * 1_000_001  # the row count is checked before any parsing
    expect_error(write(tmp_path, "big.csv", rows), "has 1000001 points", "at most 1000000")


@pytest.mark.slow
def test_too_many_points_in_json_is_rejected(tmp_path):
    doc = json.dumps({"points": [[k, 0] for k in range(1_000_001)]})
    expect_error(write(tmp_path, "big.json", doc), "has 1000001 points", "at most 1000000")


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), float("inf")])
def test_invalid_scale_is_a_parameter_error(tmp_path, scale):
    path = write(tmp_path, "s.csv", "0,0\n1,0\n2,1\n")
    with pytest.raises(ParameterError, match="scale"):
        load_shape(path, scale=scale)


# --- SVG ----------------------------------------------------------------------------------------

SVG = '<svg xmlns="http://www.w3.org/2000/svg" {canvas}>{body}</svg>'


def svg(body: str, canvas: str = 'viewBox="0 0 700 400"') -> str:
    return SVG.format(canvas=canvas, body=body)


def load_path(tmp_path: Path, d: str, name: str = "p.svg") -> np.ndarray:
    """Load an SVG holding one ``<path d=...>`` on a 700 x 400 viewBox at 1 mm per unit."""
    return load_shape(write(tmp_path, name, svg(f'<path d="{d}"/>')))


def test_svg_polyline_is_scaled_and_flipped(tmp_path):
    path = write(tmp_path, "s.svg", svg('<polyline points="100,300 200,100 300,300"/>'))
    # y_board = (400 - y_svg) * scale: the viewBox's bottom edge is the board's x axis.
    assert np.allclose(load_shape(path), [[0.1, 0.1], [0.2, 0.3], [0.3, 0.1]])


def test_svg_without_canvas_only_flips(tmp_path):
    path = write(tmp_path, "s.svg", svg('<polyline points="10,30 20,10 30,30"/>', canvas=""))
    assert np.allclose(load_shape(path, scale=0.01), [[0.1, -0.3], [0.2, -0.1], [0.3, -0.3]])


def test_svg_width_height_canvas(tmp_path):
    body = '<polyline points="10,30 20,10 30,30"/>'
    path = write(tmp_path, "s.svg", svg(body, canvas='width="100" height="50px"'))
    assert np.allclose(load_shape(path, scale=0.01), [[0.1, 0.2], [0.2, 0.4], [0.3, 0.2]])


def test_svg_path_lines_absolute_and_relative_agree(tmp_path):
    expected = [[0.1, 0.1], [0.2, 0.1], [0.25, 0.1], [0.25, 0.2], [0.3, 0.25]]
    assert np.allclose(load_path(tmp_path, "M 100 300 L 200 300 H 250 V 200 L 300 150"), expected)
    assert np.allclose(load_path(tmp_path, "m100,300 l100,0 h50 v-100 l50-50"), expected)


def test_svg_implicit_lineto_after_moveto(tmp_path):
    path = write(tmp_path, "s.svg", svg('<path d="M100 300 200 300 200 200"/>'))
    assert np.allclose(load_shape(path), [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]])


def test_svg_cubic_is_sampled_finely_and_passes_its_known_midpoint(tmp_path):
    # Symmetric cubic: its t = 1/2 point is (250, 150), 3/4 of the way to the control height.
    body = '<path d="M 100 300 C 100 100 400 100 400 300"/>'
    pts = load_shape(write(tmp_path, "c.svg", svg(body)))
    assert np.allclose(pts[[0, -1]], [[0.1, 0.1], [0.4, 0.1]])
    assert np.max(np.linalg.norm(np.diff(pts, axis=0), axis=1)) <= 0.0005 + 1e-12
    assert pts[:, 1].max() == pytest.approx(0.25, abs=1e-6)
    assert pts[np.argmax(pts[:, 1]), 0] == pytest.approx(0.25, abs=5e-4)
    assert np.allclose(load_path(tmp_path, "m100 300 c0-200 300-200 300 0"), pts)


def test_svg_smooth_and_quadratic_commands(tmp_path):
    # S mirrors the previous control point; Q/T likewise. Both make a symmetric double hump.
    s_path = load_path(tmp_path, "M 0 300 C 0 200 100 200 100 300 S 200 400 200 300")
    assert s_path[:, 1].max() == pytest.approx(0.175, abs=1e-6)  # (400 - 225) / 1000
    assert s_path[:, 1].min() == pytest.approx(0.025, abs=1e-6)  # (400 - 375) / 1000
    q_path = load_path(tmp_path, "M0 300 Q 50 200 100 300 T 200 300")
    assert q_path[:, 1].max() == pytest.approx(0.15, abs=1e-6)  # peak at (400 - 250) / 1000
    assert q_path[:, 1].min() == pytest.approx(0.05, abs=1e-6)


def test_svg_arc_is_a_half_circle(tmp_path):
    pts = load_path(tmp_path, "M 100 200 A 50 50 0 0 1 200 200")
    centre = np.array([0.15, 0.2])
    assert np.allclose(np.linalg.norm(pts - centre, axis=1), 0.05, atol=1e-9)
    assert pts[:, 1].max() == pytest.approx(0.25, abs=1e-6)  # sweep 1 runs over the top


def test_svg_transforms_of_element_and_groups_are_applied(tmp_path):
    body = (
        '<g transform="translate(100 0)"><g transform="scale(2)">'
        '<polyline transform="rotate(90)" points="0,-10 0,-20 10,-20"/></g></g>'
    )
    pts = load_shape(write(tmp_path, "t.svg", svg(body)))
    # rotate(90): (x, y) -> (-y, x); scale 2; translate x by 100; then flip about y = 400.
    assert np.allclose(pts, [[0.12, 0.4], [0.14, 0.4], [0.14, 0.38]])


def test_svg_first_element_in_document_order_outside_defs(tmp_path):
    body = (
        '<defs><path d="M 0 0 L 1 1 L 2 0"/></defs>'
        '<polyline points="100,300 200,100 300,300"/><path d="M 0 0 L 50 50 L 90 0"/>'
    )
    pts = load_shape(write(tmp_path, "d.svg", svg(body)))
    assert np.allclose(pts[0], [0.1, 0.1])


@pytest.mark.parametrize(
    ("content", "problems"),
    [
        (svg('<rect width="10" height="10"/>'), ["no visible <path>, <polyline> or <line>"]),
        (svg('<path d="M 0 0 L 10 10 M 50 50 L 60 80"/>'), ["2 subpaths", "single stroke"]),
        (svg('<path d="M 0 0 L 100 0 L 100 100 Z"/>'), ["closed"]),
        (svg('<path d="M 0 0 L 10 # 5"/>'), ["invalid path data"]),
        (svg('<path d="M 0 0 C 1 2 3"/>'), ["'C' needs 6 numbers"]),
        (svg('<path d="L 0 0 L 10 10"/>'), ["must start with a moveto"]),
        (svg('<path d="M 0 0 Z 5 5"/>'), ["invalid path data"]),
        (svg('<path d="M 0 0"/>'), ["draws nothing"]),
        (svg('<polyline points="0,0 10,10 20"/>'), ["odd number"]),
        (svg('<path d="M0,0 L100,100 L100,0 L0,100"/>'), ["crosses itself"]),
        (svg('<path transform="frobnicate(2)" d="M0,0 L1,1 L2,0"/>'), ["unsupported transform"]),
        ("<svg><path d='M 0 0'", ["not valid SVG"]),
        ("<html><path d='M 0 0 L 1 1 L 2 0'/></html>", ["<html>", "not <svg>"]),
    ],
)
def test_bad_svg_gets_one_line_errors(tmp_path, content, problems):
    expect_error(write(tmp_path, "bad.svg", content), *problems)


# --- images -------------------------------------------------------------------------------------


def test_image_round_trip_within_2_px_and_maps_pixels_to_board(tmp_path):
    truth_px = wave_px()
    path = write(tmp_path, "s.png", png_bytes(stroke_image(truth_px)))
    scale = 0.001
    pts = load_shape(path, scale=scale)
    truth = np.column_stack([truth_px[:, 0] * scale, (600 - 1 - truth_px[:, 1]) * scale])
    assert cKDTree(truth).query(pts)[0].max() < 2 * scale
    assert cKDTree(pts).query(truth)[0].max() < 2 * scale
    # Oriented left to right, ends on the true ends.
    assert np.linalg.norm(pts[0] - truth[0]) < 2 * scale
    assert np.linalg.norm(pts[-1] - truth[-1]) < 2 * scale


def test_jpeg_and_alpha_png_are_read(tmp_path):
    truth_px = wave_px(640, 480)
    image = stroke_image(truth_px, shape=(480, 640))
    ok, jpg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 85])
    assert ok
    jpeg_pts = load_shape(write(tmp_path, "s.jpg", jpg.tobytes()), scale=1.0)
    # Transparent background over black pixels: must be composited on white, not read as ink.
    rgba = np.zeros((480, 640, 4), np.uint8)
    rgba[..., 3] = np.where(image < 128, 255, 0)
    alpha_pts = load_shape(write(tmp_path, "s.png", png_bytes(rgba)), scale=1.0)
    truth = np.column_stack([truth_px[:, 0], 479 - truth_px[:, 1]])
    for pts in (jpeg_pts, alpha_pts):
        assert cKDTree(truth).query(pts)[0].max() < 2.0
        assert cKDTree(pts).query(truth)[0].max() < 2.0


def with_exif_orientation(jpeg: bytes, orientation: int) -> bytes:
    """Insert an APP1 Exif segment holding only the orientation tag (0x0112) after SOI."""
    ifd = struct.pack(">H", 1) + struct.pack(">HHIHH", 0x0112, 3, 1, orientation, 0)
    tiff = b"MM\x00*" + struct.pack(">I", 8) + ifd + struct.pack(">I", 0)
    payload = b"Exif\x00\x00" + tiff
    return jpeg[:2] + b"\xff\xe1" + struct.pack(">H", len(payload) + 2) + payload + jpeg[2:]


def test_jpeg_exif_orientation_is_applied(tmp_path):
    image = np.full((200, 400), 230, np.uint8)
    cv2.line(image, (50, 100), (350, 120), 30, 5)  # nearly horizontal as stored
    ok, jpg = cv2.imencode(".jpg", image)
    assert ok
    upright = load_shape(write(tmp_path, "a.jpg", jpg.tobytes()), scale=1.0)
    rotated = load_shape(write(tmp_path, "b.jpg", with_exif_orientation(jpg.tobytes(), 6)), 1.0)
    assert np.ptp(upright[:, 0]) > 250 and np.ptp(upright[:, 1]) < 30
    # Orientation 6: the viewer turns the picture 90 degrees clockwise, so the line stands up.
    assert np.ptp(rotated[:, 1]) > 250 and np.ptp(rotated[:, 0]) < 30


def test_several_strokes_are_counted(tmp_path):
    image = np.full((400, 700), 235, np.uint8)
    for row in (80, 200, 320):
        cv2.line(image, (50, row), (600, row + 30), 20, 5)
    image[10:12, 10:12] = 0  # a speck, not a stroke
    message = expect_error(write(tmp_path, "three.png", png_bytes(image)), "found 3 strokes")
    assert "draw a single stroke" in message


@pytest.mark.parametrize(
    ("image", "problems"),
    [
        (np.full((300, 400), 240, np.uint8), ["no stroke"]),
        (np.random.default_rng(0).normal(230, 4, (300, 400)).clip(0, 255).astype(np.uint8),
         ["no stroke"]),
        (np.full((300, 400), 20, np.uint8), ["no stroke"]),
    ],
)
def test_images_without_a_stroke(tmp_path, image, problems):
    expect_error(write(tmp_path, "blank.png", png_bytes(image)), *problems)


def test_light_stroke_on_dark_background_is_explained(tmp_path):
    image = 255 - stroke_image(wave_px(400, 300), shape=(300, 400), thickness=5)
    expect_error(write(tmp_path, "inverted.png", png_bytes(image)), "cover", "light background")


def test_stroke_crossing_itself_is_rejected_with_its_place(tmp_path):
    t = np.linspace(0.0, 3.0 * np.pi, 2000)
    curve = np.column_stack([80 + 40 * t - 70 * np.sin(t), 150 - 70 * np.cos(t)])
    path = write(tmp_path, "curl.png", png_bytes(stroke_image(curve, shape=(300, 600))))
    expect_error(path, "crosses itself", " m")


def test_forked_stroke_is_rejected(tmp_path):
    image = stroke_image(np.array([[50.0, 150.0], [550.0, 150.0]]), shape=(300, 600))
    cv2.line(image, (300, 150), (300, 280), 30, 5)
    expect_error(write(tmp_path, "fork.png", png_bytes(image)), "forks", "(0.3, 0.149) m")


def fake_png_header(width: int, height: int) -> bytes:
    """A PNG signature and IHDR chunk for a huge image, with no pixel data at all."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    chunk = struct.pack(">I", len(ihdr)) + b"IHDR" + ihdr
    return b"\x89PNG\r\n\x1a\n" + chunk + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr))


def fake_jpeg_header(width: int, height: int) -> bytes:
    """SOI, an APP0 segment and a baseline SOF0 frame header, with no scan data."""
    app0 = b"\xff\xe0" + struct.pack(">H", 16) + b"JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00"
    sof0 = b"\xff\xc0" + struct.pack(">HBHHB", 11, 8, height, width, 1) + b"\x01\x11\x00"
    return b"\xff\xd8" + app0 + sof0


@pytest.mark.parametrize(
    ("name", "data"),
    [("huge.png", fake_png_header(10_000, 6_000)), ("huge.jpg", fake_jpeg_header(9_000, 6_000))],
)
def test_images_over_50_megapixels_are_refused_from_the_header(tmp_path, name, data):
    # The data holds no pixels, so reaching the decoder would give a different error.
    expect_error(write(tmp_path, name, data), "megapixels", "at most 50")


@pytest.mark.parametrize(
    ("data", "problems"),
    [
        (b"GIF89a....", ["not a PNG or JPEG"]),
        (fake_png_header(100, 100), ["corrupt"]),
        (b"\x89PNG\r\n\x1a\n\x00", ["truncated PNG"]),
        (b"\xff\xd8\xff\xe0\x00\x10JF", ["truncated JPEG"]),
    ],
)
def test_broken_images(tmp_path, data, problems):
    expect_error(write(tmp_path, "broken.png", data), *problems)


# --- bytes API and bundled examples ------------------------------------------------------------


def test_load_shape_bytes_matches_load_shape(tmp_path):
    data = png_bytes(stroke_image(wave_px(640, 480), shape=(480, 640)))
    path = write(tmp_path, "upload.png", data)
    assert np.array_equal(load_shape_bytes(data, "upload.png", 0.001), load_shape(path))
    with pytest.raises(ShapeError, match="^upload.csv: the file is empty$"):
        load_shape_bytes(b"", "upload.csv", 0.001)
    with pytest.raises(ShapeError, match="unknown shape format"):
        load_shape_bytes(data, "upload.gif", 0.001)


def test_bundled_examples_fit_the_board():
    assert set(FORMATS) == {".csv", ".json", ".svg", ".png", ".jpg", ".jpeg", ".dxf"}
    polyline = load_shape(ASSETS / "polyline.csv")
    for name in ("polyline.json", "polyline.svg"):
        assert np.allclose(load_shape(ASSETS / name), polyline, atol=1e-12)
    drawn = load_shape(ASSETS / "drawn_stroke.png", scale=0.001)
    for pts in (polyline, drawn):
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        assert np.all(lo > 0.03) and hi[0] < 0.67 and hi[1] < 0.37  # on a 0.7 x 0.4 m board
    span = drawn.max(axis=0) - drawn.min(axis=0)
    assert 0.45 < span[0] < 0.55 and 0.2 < span[1] < 0.3
