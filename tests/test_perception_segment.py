import cv2
import numpy as np
import pytest

from core.errors import ParameterError
from core.perception.segment import SegmentParams, segment_cable

BOARD_RGB = (140, 115, 90)  # the work cell's board colour under light
CABLE_RGB = (204, 26, 26)  # the simulator's cable jacket (0.8, 0.1, 0.1)


def _image(color=CABLE_RGB, thickness=4):
    img = np.empty((120, 160, 3), np.uint8)
    img[:] = BOARD_RGB
    img[:20] = 0  # black surroundings
    cv2.rectangle(img, (120, 60), (150, 100), (217, 217, 222), -1)  # off-white gripper
    drawn = np.zeros(img.shape[:2], np.uint8)
    pts = np.array([[10, 40], [60, 90], [110, 30]], np.int32)
    cv2.polylines(img, [pts], False, color, thickness)
    cv2.polylines(drawn, [pts], False, 255, thickness)
    return img, drawn


def _iou(a, b):
    a, b = a > 0, b > 0
    return (a & b).sum() / (a | b).sum()


def test_segments_the_red_cable_and_nothing_else():
    img, drawn = _image()
    mask = segment_cable(img)
    assert mask.dtype == np.uint8 and mask.shape == drawn.shape
    assert set(np.unique(mask)) <= {0, 255}
    assert _iou(mask, drawn) > 0.95


@pytest.mark.parametrize(("rgb", "found"), [
    ((204, 26, 60), True),  # hue ~348 deg: inside the window across the 0/360 wrap
    ((204, 60, 26), True),  # hue ~12 deg
    ((204, 140, 26), False),  # hue ~38 deg, orange: outside 0 +- 20 deg
    ((26, 204, 26), False),  # green
    ((70, 50, 50), False),  # dull red, saturation 0.29 < 0.5
])
def test_hue_window_wraps_around_red(rgb, found):
    img, drawn = _image(rgb)
    mask = segment_cable(img)
    assert (_iou(mask, drawn) > 0.9) == found
    if not found:
        assert mask.sum() == 0


def test_window_for_a_known_colour():
    params = SegmentParams.for_color((0.1, 0.2, 0.8, 1.0))
    assert params.hue_deg == pytest.approx(231.43, abs=0.01)
    blue, drawn = _image((26, 51, 204))
    assert _iou(segment_cable(blue, params), drawn) > 0.95
    red, _ = _image()
    assert segment_cable(red, params).sum() == 0


def test_closing_joins_a_one_pixel_notch():
    img, _ = _image(thickness=3)
    img[:, 35] = BOARD_RGB  # a one-pixel-wide cut across the cable
    n_open = cv2.connectedComponents(segment_cable(img, SegmentParams(close_px=0)))[0] - 1
    n_closed = cv2.connectedComponents(segment_cable(img))[0] - 1
    assert (n_open, n_closed) == (2, 1)


def test_opening_removes_speckle():
    img, _ = _image(thickness=5)
    img[100, 20] = CABLE_RGB
    assert segment_cable(img)[100, 20] == 255
    assert segment_cable(img, SegmentParams(open_px=3))[100, 20] == 0


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"hue_deg": 400.0}, "hue_deg must be in"),
    ({"sat_min": 1.5}, "sat_min must be in"),
    ({"close_px": -1}, "close_px must be an integer >= 0"),
])
def test_invalid_params_are_rejected(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        SegmentParams(**kwargs)


def test_grey_colour_and_bad_images_are_rejected():
    with pytest.raises(ParameterError, match="grey"):
        SegmentParams.for_color((0.5, 0.5, 0.5))
    with pytest.raises(ParameterError, match="uint8 RGB image"):
        segment_cable(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(ParameterError, match="uint8 RGB image"):
        segment_cable(np.zeros((10, 10), np.uint8))
