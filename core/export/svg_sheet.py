"""The board drawing as one 1:1 SVG sheet: the DXF rendered on a page the drawing's size.

The sheet is ``extent / 25.4`` inches wide and high, so a drawing millimetre is a millimetre of
the SVG's physical size; a viewer or a plotter that honours the size prints it 1:1.
"""

from __future__ import annotations

import io

from matplotlib import rc_context
from matplotlib.figure import Figure

from core.export.pdf_tiler import draw_document

_INCH_MM = 25.4


def svg_sheet(doc, extent_mm: tuple[float, float, float, float]) -> bytes:
    """``doc``'s model space over ``extent_mm`` (x_min, y_min, x_max, y_max) as SVG bytes."""
    x0, y0, x1, y1 = extent_mm
    figure = Figure(figsize=((x1 - x0) / _INCH_MM, (y1 - y0) / _INCH_MM))
    axes = figure.add_axes((0.0, 0.0, 1.0, 1.0))
    draw_document(doc, axes)
    axes.set_xlim(x0, x1)
    axes.set_ylim(y0, y1)
    buffer = io.BytesIO()
    with rc_context({"svg.fonttype": "none"}):
        figure.savefig(buffer, format="svg")
    return buffer.getvalue()
