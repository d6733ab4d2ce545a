"""Exports for line engineers: the fixture table (CSV) and a dimensioned board drawing (SVG/PDF)."""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path
from typing import NamedTuple

# Figures are built without pyplot: its global state is not safe in the server's worker threads.
from matplotlib import rc_context
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from core.atomic import write_atomic
from core.planning.layout import Layout
from workbench.board import board_size_m

CSV_HEADER: tuple[str, ...] = ("id", "x_m", "y_m", "opening_deg", "reason")
REASON_COLOURS: dict[str, str] = {
    "curvature": "#d62728",
    "shape_error": "#1f77b4",
    "sag": "#2ca02c",
}
_MM = 1e3


class ExportPaths(NamedTuple):
    """Files written by :func:`export_layout`."""

    csv: Path
    svg: Path
    pdf: Path


def opening_angle_deg(opening: tuple[float, float]) -> float:
    """Angle of the opening direction u from the board's +x axis, in [deg] in (-180, 180]."""
    return math.degrees(math.atan2(opening[1], opening[0]))


def fixture_table_csv(layout: Layout) -> str:
    """The fixture table: id, x [m], y [m], opening angle [deg], reason; one row per fixture.

    x, y is where the clip holds the cable (:func:`core.sim.clip.entry_for_hold` gives its
    mouth, out along the opening).
    """
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_HEADER)
    for fx in layout.fixtures:
        x, y = (float(v) for v in fx.position)
        writer.writerow(
            [fx.id, f"{x:.4f}", f"{y:.4f}", f"{opening_angle_deg(fx.opening):.1f}", fx.reason]
        )
    return out.getvalue()


def board_drawing(layout: Layout, board_size: tuple[float, float] | None = None) -> Figure:
    """A top view of the board in [mm]: outline, size, shape, fixtures, openings, ids, positions."""
    board_size = board_size or board_size_m()
    width_mm, height_mm = board_size[0] * _MM, board_size[1] * _MM
    fig = Figure(figsize=(11.0, 7.5))
    ax = fig.subplots()
    ax.add_patch(Rectangle((0, 0), width_mm, height_mm, fill=False, lw=1.5, color="black"))
    pts = layout.points * _MM
    ax.plot(pts[:, 0], pts[:, 1], color="0.45", lw=1.2, label="desired shape")
    arrow_mm = 25.0
    for fx in layout.fixtures:
        x, y = fx.position * _MM
        colour = REASON_COLOURS[fx.reason]
        ax.plot(x, y, "s", ms=8, mfc="white", mec=colour, mew=2)
        ax.annotate(
            "",
            xy=(x + arrow_mm * fx.opening[0], y + arrow_mm * fx.opening[1]),
            xytext=(x, y),
            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.5},
        )
        # Label on the side opposite the opening, so arrow and text never overlap.
        lx, ly = x - 18.0 * fx.opening[0], y - 18.0 * fx.opening[1]
        ax.text(
            lx,
            ly,
            f"{fx.id}\n({x:.0f}, {y:.0f})",
            ha="center",
            va="center",
            fontsize=7,
            color=colour,
        )
    for reason, colour in REASON_COLOURS.items():
        ax.plot([], [], "s", mfc="white", mec=colour, mew=2, label=f"fixture: {reason}")
    _dimension(ax, (0, -30), (width_mm, -30), f"{width_mm:.0f} mm")
    _dimension(ax, (-30, 0), (-30, height_mm), f"{height_mm:.0f} mm", vertical=True)
    ax.set_aspect("equal")
    ax.set_xlim(-70, width_mm + 20)
    ax.set_ylim(-70, height_mm + 20)
    ax.set_xlabel("x [mm] (origin: lower-left board corner)")
    ax.set_ylabel("y [mm]")
    ax.set_title(
        f"Clipwright board drawing: {len(layout.fixtures)} fixtures, "
        f"shape length {layout.length * _MM:.0f} mm, J_s = {layout.shape_cost:.2e} m²"
    )
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.tight_layout()
    return fig


def _dimension(ax, start, end, text: str, vertical: bool = False) -> None:
    ax.annotate("", xy=end, xytext=start, arrowprops={"arrowstyle": "<|-|>", "lw": 0.8})
    mid = ((start[0] + end[0]) / 2, (start[1] + end[1]) / 2)
    ax.text(
        mid[0],
        mid[1],
        text,
        ha="center",
        va="center",
        rotation=90 if vertical else 0,
        fontsize=8,
        backgroundcolor="white",
    )


def drawing_bytes(layout: Layout, fmt: str) -> bytes:
    """The board drawing rendered as ``svg`` or ``pdf`` bytes."""
    buffer = io.BytesIO()
    # SVG text stays text (searchable, editable in CAD tools) instead of glyph outlines.
    with rc_context({"svg.fonttype": "none"}):
        board_drawing(layout).savefig(buffer, format=fmt)
    return buffer.getvalue()


def export_layout(layout: Layout, folder: str | os.PathLike, stem: str) -> ExportPaths:
    """Write ``stem``.csv, ``stem``.svg and ``stem``.pdf atomically into ``folder``."""
    root = Path(folder)
    return ExportPaths(
        csv=write_atomic(root / f"{stem}.csv", fixture_table_csv(layout)),
        svg=write_atomic(root / f"{stem}.svg", drawing_bytes(layout, "svg")),
        pdf=write_atomic(root / f"{stem}.pdf", drawing_bytes(layout, "pdf")),
    )
