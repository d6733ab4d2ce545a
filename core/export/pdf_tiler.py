"""``board.pdf``: the DXF drawing itself, printed 1:1 over A4 or A3 pages.

The DXF document is rendered by ezdxf's matplotlib frontend, tile by tile, into an axes that
spans the page's drawing area exactly, its limits in drawing millimetres: a figure of ``mm / 25.4``
inches and an axes of the area's size make one drawing millimetre one printed millimetre. Every
page then shows its tile (:mod:`core.export.tiles`) with crop marks at the area's corners, the
page's place in the grid and a 100 mm scale bar to check the print with a ruler. Page 1 is the
cover: the title block, the page map (not to scale) and how to print and assemble.
"""

from __future__ import annotations

import io
from collections.abc import Callable

from ezdxf import bbox
from ezdxf.addons.drawing import Frontend, RenderContext
from ezdxf.addons.drawing.config import BackgroundPolicy, Configuration
from ezdxf.addons.drawing.matplotlib import MatplotlibBackend
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from core.export.job import ExportJob
from core.export.tiles import BOTTOM_MARGIN_MM, MARGIN_MM, TileGrid
from core.export.title_block import title_lines

_INCH_MM = 25.4
#: The scale bar: its length, thickness and lower-left corner on every page, in [mm].
SCALE_BAR_MM = 100.0
SCALE_BAR_HEIGHT_MM = 2.5
SCALE_BAR_AT_MM = (MARGIN_MM, 9.0)
CROP_MARK_MM = (2.0, 7.0)  # from, to: distance from the area's corner along each edge
_FONT_PT = 7.0


def pdf_bytes(doc, job: ExportJob, grid: TileGrid) -> bytes:
    """The cover and every tile of ``doc`` (the board's ezdxf document) as one PDF.

    Each tile renders only the entities whose bounding box meets its window, so a page holds
    its own part of the drawing, not all of it clipped.
    """
    boxes = {e.dxf.handle: bbox.extents([e], fast=True) for e in doc.modelspace()}
    buffer = io.BytesIO()
    with PdfPages(buffer, metadata={"Title": f"Clipwright board drawing: {job.name}",
                                    "Creator": "clipwright export"}) as pdf:
        pdf.savefig(_cover(job, grid))
        for row in range(grid.rows):
            for column in range(grid.columns):
                window = grid.window_mm(row, column)
                figure = _figure(grid)
                w, h = grid.page_mm
                aw, ah = grid.area_mm
                axes = figure.add_axes((MARGIN_MM / w, BOTTOM_MARGIN_MM / h, aw / w, ah / h))
                draw_document(doc, axes, lambda e, at=window: _meets(boxes.get(e.dxf.handle), at))
                axes.set_xlim(window[0], window[2])
                axes.set_ylim(window[1], window[3])
                _page_furniture(figure, job, grid, row, column)
                pdf.savefig(figure)
    return buffer.getvalue()


def _meets(box, window: tuple[float, float, float, float]) -> bool:
    """Whether an entity's bounding box (None or empty: unknown, kept) meets ``window``."""
    if box is None or not box.has_data:
        return True
    x0, y0, x1, y1 = window
    return box.extmin.x <= x1 and box.extmax.x >= x0 and box.extmin.y <= y1 and box.extmax.y >= y0


def _figure(grid: TileGrid):
    w, h = grid.page_mm
    return Figure(figsize=(w / _INCH_MM, h / _INCH_MM))


def draw_document(doc, axes, keep: Callable[[object], bool] | None = None) -> None:
    """Render ``doc``'s model space (the entities ``keep`` accepts) into ``axes``, black on white.

    The axes' limits are left for the caller to set.
    """
    config = Configuration(background_policy=BackgroundPolicy.WHITE, min_lineweight=0.18)
    backend = MatplotlibBackend(axes, adjust_figure=False)
    Frontend(RenderContext(doc), backend, config=config).draw_layout(doc.modelspace(),
                                                                     filter_func=keep)
    axes.set_aspect("auto")
    axes.set_axis_off()


def _page_mm(figure, x_mm: float, y_mm: float) -> tuple[float, float]:
    """Figure fraction of a page point given in [mm] from the lower-left corner."""
    w, h = (v * _INCH_MM for v in figure.get_size_inches())
    return x_mm / w, y_mm / h


def _line(figure, points_mm, **style):
    xs, ys = zip(*(_page_mm(figure, x, y) for x, y in points_mm), strict=True)
    line = Line2D(xs, ys, transform=figure.transFigure, color="black", **style)
    figure.add_artist(line)
    return line


def _text(figure, x_mm: float, y_mm: float, text: str, **style):
    x, y = _page_mm(figure, x_mm, y_mm)
    return figure.text(x, y, text, fontsize=style.pop("fontsize", _FONT_PT), **style)


def scale_bar(figure) -> list:
    """The 100 mm bar (solid black), its end ticks and its caption, in page millimetres."""
    x, y = SCALE_BAR_AT_MM
    fx, fy = _page_mm(figure, x, y)
    fw, fh = _page_mm(figure, SCALE_BAR_MM, SCALE_BAR_HEIGHT_MM)
    bar = Rectangle((fx, fy), fw, fh, transform=figure.transFigure, facecolor="black",
                    edgecolor="none")
    figure.add_artist(bar)
    artists = [bar]
    for at, label in ((0.0, "0"), (SCALE_BAR_MM / 2, "50"), (SCALE_BAR_MM, "100 mm")):
        artists.append(_line(figure, [(x + at, y - 1.5), (x + at, y)], lw=0.5))
        artists.append(_text(figure, x + at, y - 4.5, label, ha="center", fontsize=6))
    artists.append(_text(figure, x + SCALE_BAR_MM + 4, y, "scale bar: 100 mm at 1:1 -- "
                         "print at 100 % (actual size) and check it with a ruler", fontsize=6))
    return artists


def _crop_marks(figure, grid: TileGrid) -> list:
    aw, ah = grid.area_mm
    near, far = CROP_MARK_MM
    artists = []
    for cx, sx in ((MARGIN_MM, -1), (MARGIN_MM + aw, 1)):
        for cy, sy in ((BOTTOM_MARGIN_MM, -1), (BOTTOM_MARGIN_MM + ah, 1)):
            artists.append(_line(figure, [(cx + sx * near, cy), (cx + sx * far, cy)], lw=0.4))
            artists.append(_line(figure, [(cx, cy + sy * near), (cx, cy + sy * far)], lw=0.4))
    return artists


def _page_furniture(figure, job: ExportJob, grid: TileGrid, row: int, column: int) -> list:
    """Crop marks, the page's label and neighbours, and the scale bar of one tile page."""
    page = grid.page_number(row, column)
    total = grid.count + 1
    neighbours = [f"{side} p. {grid.page_number(r, c)}" for side, r, c in (
        ("left", row, column - 1), ("right", row, column + 1),
        ("above", row - 1, column), ("below", row + 1, column))
        if 0 <= r < grid.rows and 0 <= c < grid.columns]
    x0, y0, _, _ = grid.window_mm(row, column)
    w, h = grid.page_mm
    label = (f"{job.name} -- page {page} of {total}: row {row + 1}, column {column + 1} of "
             f"{grid.rows} x {grid.columns} -- {'; '.join(neighbours) or 'single tile'} -- "
             f"lower-left of the area at x {x0:.1f}, y {y0:.1f} mm -- cut at the crop marks, "
             f"butt edge to edge")
    artists = _crop_marks(figure, grid)
    artists.append(_text(figure, MARGIN_MM, h - MARGIN_MM + 3.5, label, fontsize=6))
    artists.append(_text(figure, w - MARGIN_MM, 3.0, f"{grid.paper}, 1:1, mm", ha="right",
                         fontsize=6))
    return artists + scale_bar(figure)


def _cover(job: ExportJob, grid: TileGrid):
    """Page 1: title block, page map with the tiles' page numbers, instructions, scale bar."""
    figure = _figure(grid)
    w, h = grid.page_mm
    top = h - MARGIN_MM - 4
    _text(figure, MARGIN_MM, top, f"Clipwright board drawing: {job.name}", fontsize=12,
          weight="bold")
    for k, (label, value) in enumerate(title_lines(job)):
        y = top - 8 - 4.6 * k
        _text(figure, MARGIN_MM, y, label, fontsize=_FONT_PT, weight="bold")
        _text(figure, MARGIN_MM + 24, y, value, fontsize=_FONT_PT, wrap=True)
    steps = (f"Print pages 2-{grid.count + 1} at 100 % (actual size, no fit to page) on "
             f"{grid.paper}; check the 100 mm scale bar on every page with a ruler. Cut each "
             f"page at its crop marks and butt the pages edge to edge as the map shows.")
    _text(figure, MARGIN_MM, top - 12 - 4.6 * len(title_lines(job)), steps, fontsize=_FONT_PT,
          wrap=True)
    map_top = top - 24 - 4.6 * len(title_lines(job))
    _page_map(figure, job, grid, (MARGIN_MM, BOTTOM_MARGIN_MM + 4, w - 2 * MARGIN_MM,
                                  map_top - BOTTOM_MARGIN_MM - 4))
    scale_bar(figure)
    return figure


def _page_map(figure, job: ExportJob, grid: TileGrid, box_mm) -> None:
    """The tiles over the board, the cable and the clips, fitted into ``box_mm``."""
    w, h = grid.page_mm
    x, y, bw, bh = box_mm
    axes = figure.add_axes((x / w, y / h, bw / w, bh / h))
    length, width = (v * 1e3 for v in job.board_size_m)
    axes.add_patch(Rectangle((0, 0), length, width, fill=False, lw=1.0, color="black"))
    points = job.layout.points * 1e3
    axes.plot(points[:, 0], points[:, 1], color="tab:blue", lw=1.0)
    for p in job.placements:
        mx, my = p.mount_xy_m * 1e3
        axes.plot(mx, my, "s", ms=3, color="tab:red" if not p.is_holder else "tab:purple")
        axes.annotate(p.id, (mx, my), xytext=(3, 3), textcoords="offset points", fontsize=5)
    tw, th = grid.area_mm
    for row in range(grid.rows):
        for column in range(grid.columns):
            x0, y0, _, _ = grid.window_mm(row, column)
            axes.add_patch(Rectangle((x0, y0), tw, th, fill=False, lw=0.6, ls="--",
                                     color="0.4"))
            axes.text(x0 + tw / 2, y0 + th / 2, f"p. {grid.page_number(row, column)}",
                      ha="center", va="center", fontsize=9, color="0.4")
    axes.set_aspect("equal")
    axes.set_title("page map (not to scale)", fontsize=_FONT_PT)
    axes.set_xticks([])
    axes.set_yticks([])
