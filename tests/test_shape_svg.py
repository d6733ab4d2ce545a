"""SVG as drawing programs write it: physical units, hidden elements, <line> and <use>."""

import numpy as np
import pytest

from core.errors import ShapeError
from core.shape.loaders import load_shape_bytes
from core.shape.svg import MAX_ELEMENTS
from workbench.cli import main

NS = 'xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'


def svg(body: str, canvas: str = 'viewBox="0 0 700 400"') -> bytes:
    return f"<svg {NS} {canvas}>{body}</svg>".encode()


def load(data: bytes, scale: float = 0.001, override: bool = False) -> np.ndarray:
    return load_shape_bytes(data, "d.svg", scale, scale_override=override)


def length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


# Inkscape: a 200 mm x 100 mm page whose viewBox is in px (96 per inch).
INKSCAPE = svg('<path d="M 0,50 H 377.95 V 300"/>',
               'width="200mm" height="100mm" viewBox="0 0 755.906 377.953"')


def test_inkscape_page_comes_in_at_its_true_size():
    pts = load(INKSCAPE)
    assert length(pts) == pytest.approx(0.1 + (300 - 50) * 0.2 / 755.906, rel=1e-4)
    assert pts[:, 0].max() == pytest.approx(0.1, rel=1e-4)


def test_an_explicit_scale_overrides_the_units():
    assert length(load(INKSCAPE, scale=0.001, override=True)) == pytest.approx(0.62795, rel=1e-4)


@pytest.mark.parametrize(
    ("width", "metres"),
    [("10cm", 0.1), ("100mm", 0.1), ("3.937in", 0.1), ("283.46pt", 0.1), ("23.622pc", 0.1),
     ("377.95px", 0.1)],
)
def test_absolute_units_with_a_viewbox(width, metres):
    data = svg('<polyline points="0,10 100,10 100,60"/>',
               f'width="{width}" height="{width}" viewBox="0 0 100 100"')
    assert load(data)[:, 0].max() == pytest.approx(metres, rel=1e-4)


def test_units_without_a_viewbox_make_a_user_unit_one_css_px():
    data = svg('<polyline points="0,10 96,10 96,60"/>', 'width="200mm" height="200mm"')
    assert load(data)[:, 0].max() == pytest.approx(0.0254, rel=1e-6)


def test_unitless_sizes_use_the_scale():
    data = svg('<polyline points="0,10 100,10 100,60"/>', 'width="100" height="100"')
    assert load(data, scale=0.002)[:, 0].max() == pytest.approx(0.2)


@pytest.mark.parametrize(
    "hidden",
    [
        '<path display="none" d="M0 0 L 600 0 L 600 300"/>',
        '<path style="fill:none;display:none" d="M0 0 L 600 0 L 600 300"/>',
        '<path visibility="hidden" d="M0 0 L 600 0 L 600 300"/>',
        '<g display="none"><path d="M0 0 L 600 0 L 600 300"/></g>',
        '<g style="visibility:hidden"><g><path d="M0 0 L 600 0 L 600 300"/></g></g>',
        '<g display="none"><path visibility="visible" d="M0 0 L 600 0 L 600 300"/></g>',
    ],
)
def test_hidden_elements_are_skipped(hidden):
    pts = load(svg(hidden + '<polyline points="10,390 110,390 110,290"/>'))
    assert pts[0] == pytest.approx([0.01, 0.01])


def test_a_visible_child_of_a_hidden_group_is_drawn():
    body = '<g visibility="hidden"><path visibility="visible" d="M10 390 L 110 390 L 110 290"/></g>'
    assert load(svg(body))[0] == pytest.approx([0.01, 0.01])


def test_line_elements_are_read():
    pts = load(svg('<line x1="100" y1="300" x2="400" y2="300"/>'))
    assert pts[0] == pytest.approx([0.1, 0.1]) and pts[-1] == pytest.approx([0.4, 0.1])
    assert np.allclose(pts[:, 1], 0.1) and length(pts) == pytest.approx(0.3)


@pytest.mark.parametrize("href", ['href="#cable"', 'xlink:href="#cable"'])
def test_use_draws_its_referenced_element_where_it_is_placed(href):
    body = ('<defs><polyline id="cable" points="0,0 100,0 100,50"/></defs>'
            f'<use {href} x="50" y="100" transform="translate(10 0)"/>')
    pts = load(svg(body))
    assert pts[0] == pytest.approx([0.06, 0.3])
    assert pts[-1] == pytest.approx([0.16, 0.25])


def test_use_of_a_missing_id_draws_nothing():
    with pytest.raises(ShapeError, match="no visible <path>"):
        load(svg('<use href="#nothing"/>'))


def test_malformed_path_data_is_still_one_line():
    with pytest.raises(ShapeError, match=r"^d.svg: invalid path data .*'Q' needs 4") as info:
        load(svg('<path d="M0 0 L 10 10 Q 1"/>'))
    assert "\n" not in str(info.value)


def test_too_many_elements_are_refused():
    body = "<g/>" * (MAX_ELEMENTS + 1)
    with pytest.raises(ShapeError, match=f"at most {MAX_ELEMENTS} are read"):
        load(svg(body))


def test_cli_plans_the_inkscape_file_at_its_size(tmp_path, capsys):
    path = tmp_path / "page.svg"
    path.write_bytes(INKSCAPE)
    assert main(["plan", str(path)]) == 0
    shown = float(capsys.readouterr().out.split(": ")[1].split(" m,")[0])
    assert shown == pytest.approx(0.1 + 250 * 0.2 / 755.906, abs=0.002)  # not 3.78 times that


@pytest.mark.slow
def test_a_path_of_too_many_curves_is_refused_before_sampling():
    import time  # noqa: PLC0415

    d = "M0 0 " + " ".join("c 1000 0 1000 1000 0 1000" for _ in range(40_000))
    start = time.perf_counter()  # within the command bound, but 40k curves of 4096 samples
    with pytest.raises(ShapeError, match="more than 1000000 points"):
        load(svg(f'<path d="{d}"/>'))
    assert time.perf_counter() - start < 20.0


def _calls(fn) -> int:
    """Function calls (Python and C) made by ``fn()``: a deterministic measure of its work."""
    import cProfile  # noqa: PLC0415
    import pstats  # noqa: PLC0415

    profile = cProfile.Profile()
    try:
        profile.runcall(fn)
    except ShapeError:
        pass
    return pstats.Stats(profile).total_calls


def test_a_path_over_the_command_bound_is_refused_naming_it():
    from core.shape.svg_path import MAX_PATH_SEGMENTS, path_points  # noqa: PLC0415

    explicit = "M0 0" + " l1 0" * MAX_PATH_SEGMENTS  # one more than the bound, with the M
    with pytest.raises(ShapeError, match=f"at most {MAX_PATH_SEGMENTS}$") as info:
        path_points(explicit, "p.svg", 1.0)
    assert "\n" not in str(info.value)
    assert _calls(lambda: path_points(explicit, "p.svg", 1.0)) < 1000  # before parsing
    implicit = "M0 0 l" + " 1 0" * MAX_PATH_SEGMENTS
    with pytest.raises(ShapeError, match=f"more than {MAX_PATH_SEGMENTS} commands"):
        path_points(implicit, "p.svg", 1.0)


def test_reading_a_path_is_linear_in_its_commands():
    from core.shape.svg_path import path_points  # noqa: PLC0415

    def work(n):
        return _calls(lambda: path_points("M0 0" + " c 1,2 3,4 5,-1 q 1 1 2 0" * n, "p", 0.5))

    small, large = work(500), work(5000)
    assert large < 10.5 * small  # ten times the commands, ten times the work (not more)
    assert large / 10_000 < 60  # and a few dozen calls per command, none per sample


def test_curves_are_sampled_on_their_bernstein_polynomials():
    from core.shape.svg_path import MIN_CURVE_SAMPLES, path_points  # noqa: PLC0415

    # Cubic, then S reflecting its last control (1, 1) through (1, 0) to (1, -1), then a
    # quadratic and T reflecting (2.5, 1) through (3, 0) to (3.5, -1). Spacing 10: fewest samples.
    pts = path_points("M0 0 C 0 1 1 1 1 0 S 2 -1 2 0 Q 2.5 1 3 0 T 4 0", "p", 10.0)
    n = MIN_CURVE_SAMPLES
    t = np.arange(1, n + 1)[:, None] / n

    def cubic(a, b, c, d):
        a, b, c, d = map(np.array, (a, b, c, d))
        return (1 - t) ** 3 * a + 3 * (1 - t) ** 2 * t * b + 3 * (1 - t) * t**2 * c + t**3 * d

    def quad(a, b, c):
        a, b, c = map(np.array, (a, b, c))
        return (1 - t) ** 2 * a + 2 * (1 - t) * t * b + t**2 * c

    expected = np.vstack([[[0, 0]], cubic((0, 0), (0, 1), (1, 1), (1, 0)),
                          cubic((1, 0), (1, -1), (2, -1), (2, 0)), quad((2, 0), (2.5, 1), (3, 0)),
                          quad((3, 0), (3.5, -1), (4, 0))])
    np.testing.assert_allclose(pts, expected, atol=1e-12)
