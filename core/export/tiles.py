"""How a 1:1 drawing is cut into printed pages: paper, orientation, margins, the tile grid.

Each page has a drawing area inside fixed margins; the tiles abut, so cutting every page
along its crop marks and butting the sheets edge to edge rebuilds the drawing at 1:1. The
orientation that needs fewer pages is taken (landscape on a tie); the grid is centred on the
drawing. Page 1 is the cover (title block and page map); tiles follow row by row from the top
left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core.errors import ParameterError

#: Paper sizes (width, height) in portrait, in [mm] (ISO 216).
PAPERS: dict[str, tuple[float, float]] = {"A4": (210.0, 297.0), "A3": (297.0, 420.0)}
#: Margins left, right, top of every page, in [mm]; most printers print to 5 mm of the edge.
MARGIN_MM = 10.0
#: Bottom margin, with the scale bar and the page's label, in [mm].
BOTTOM_MARGIN_MM = 20.0


@dataclass(frozen=True)
class TileGrid:
    """The pages of one drawing on one paper.

    Attributes:
        paper: ``A4`` or ``A3``.
        page_mm: The page (width, height) in the chosen orientation, in [mm].
        columns: Tiles across.
        rows: Tiles down.
        x0_mm: Drawing x at the left edge of the leftmost tiles' areas, in [mm].
        y0_mm: Drawing y at the bottom edge of the lowest tiles' areas, in [mm].
    """

    paper: str
    page_mm: tuple[float, float]
    columns: int
    rows: int
    x0_mm: float
    y0_mm: float

    @property
    def area_mm(self) -> tuple[float, float]:
        """The drawing area of one page (width, height), in [mm]."""
        return (self.page_mm[0] - 2 * MARGIN_MM,
                self.page_mm[1] - MARGIN_MM - BOTTOM_MARGIN_MM)

    @property
    def count(self) -> int:
        """Number of tile pages (the cover not counted)."""
        return self.columns * self.rows

    def window_mm(self, row: int, column: int) -> tuple[float, float, float, float]:
        """Drawing coordinates (x_min, y_min, x_max, y_max) of tile ``row`` (0 = top), [mm]."""
        w, h = self.area_mm
        x = self.x0_mm + column * w
        y = self.y0_mm + (self.rows - 1 - row) * h
        return x, y, x + w, y + h

    def page_number(self, row: int, column: int) -> int:
        """1-based page of tile (row, column); the cover is page 1."""
        return 2 + row * self.columns + column


def tile_grid(extent_mm: tuple[float, float, float, float], paper: str) -> TileGrid:
    """The grid that covers ``extent_mm`` (x_min, y_min, x_max, y_max) with the fewest pages."""
    if paper not in PAPERS:
        raise ParameterError(f"paper must be one of {', '.join(PAPERS)}, got {paper!r}")
    x_min, y_min, x_max, y_max = extent_mm
    width, height = x_max - x_min, y_max - y_min
    best = None
    short, long_ = PAPERS[paper]
    for page in ((long_, short), (short, long_)):  # landscape first: it wins ties
        probe = TileGrid(paper, page, 1, 1, 0.0, 0.0)
        w, h = probe.area_mm
        columns, rows = max(1, math.ceil(width / w - 1e-9)), max(1, math.ceil(height / h - 1e-9))
        if best is None or columns * rows < best.count:
            best = TileGrid(paper, page, columns, rows,
                            x_min - (columns * w - width) / 2, y_min - (rows * h - height) / 2)
    return best
