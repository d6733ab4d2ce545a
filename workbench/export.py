"""The Session panel's export: the line engineer's drawing and tables (:mod:`core.export`).

Writes, for an export named ``stem``, ``stem.dxf`` (1:1, mm), ``stem.pdf`` (the same drawing
tiled 1:1 over A4 pages), ``stem.svg`` (one 1:1 sheet), ``stem_bom.csv`` and
``stem_fixtures.csv`` into the exports folder, the same content ``clipwright export`` writes.
The session's cable and clip go into the drawing when given.

The last export's contents are kept, so the downloads that follow a save are not rendered
again (rendering the PDF takes seconds).
"""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import NamedTuple

from core.atomic import write_atomic
from core.export.document import source_from_layout
from core.export.dxf_writer import build_dxf, drawing_extent_mm
from core.export.fixture_table import fixture_table_csv as table_csv
from core.export.job import ExportJob, build_job
from core.export.svg_sheet import svg_sheet
from core.export.writer import export_contents
from core.planning.layout import Layout
from core.sim.cable import CableParams
from core.sim.clip import ClipParams

#: Colours of the fixtures by reason, as the workbench's scene draws them.
REASON_COLOURS: dict[str, str] = {
    "curvature": "#d62728",
    "shape_error": "#1f77b4",
    "sag": "#2ca02c",
}
#: Paper the workbench's PDF is tiled over.
PAPER = "A4"
_SUFFIXES: dict[str, str] = {
    "board.dxf": ".dxf", "board.pdf": ".pdf", "board.svg": ".svg", "bom.csv": "_bom.csv",
    "fixtures.csv": "_fixtures.csv",
}


class ExportPaths(NamedTuple):
    """Files written by :func:`export_layout`."""

    dxf: Path
    pdf: Path
    svg: Path
    bom: Path
    fixtures: Path


class _Cached(NamedTuple):
    layout: Layout
    name: str
    cable: CableParams | None
    clip: ClipParams | None
    files: dict[str, bytes]


_lock = threading.Lock()
_last: list[_Cached] = []


def export_contents_for(layout: Layout, name: str | None = None,
                        cable: CableParams | None = None,
                        clip: ClipParams | None = None) -> dict[str, bytes]:
    """Every file's bytes by its ``clipwright export`` name (plus ``board.svg``).

    The last export of the same layout object, cable and clip is reused when ``name`` is None
    or the same.
    """
    with _lock:
        if _last:
            last = _last[0]
            if (last.layout is layout and (last.cable, last.clip) == (cable, clip)
                    and name in (None, last.name)):
                return last.files
    name = name or "layout"
    job = build_job(source_from_layout(layout, name, cable, clip))
    files, _ = export_contents(job, PAPER)
    files = {**files, "board.svg": svg_sheet_for(job)}
    with _lock:
        _last[:] = [_Cached(layout, name, cable, clip, files)]
    return files


def svg_sheet_for(job: ExportJob) -> bytes:
    """The job's drawing as one 1:1 SVG sheet."""
    return svg_sheet(build_dxf(job), drawing_extent_mm(job))


def fixture_table_csv(layout: Layout, cable: CableParams | None = None,
                      clip: ClipParams | None = None) -> str:
    """``fixtures.csv``: holders and fixtures with hold and mount points in [mm] (no drawing)."""
    return table_csv(build_job(source_from_layout(layout, "layout", cable, clip)).placements)


def drawing_bytes(layout: Layout, fmt: str) -> bytes:
    """The board drawing as ``pdf`` (tiled 1:1), ``svg`` (one 1:1 sheet) or ``dxf`` bytes."""
    files = export_contents_for(layout)
    name = f"board.{fmt}"
    if name not in files:
        raise ValueError(f"drawing format must be pdf, svg or dxf, got {fmt!r}")
    return files[name]


def export_layout(layout: Layout, folder: str | os.PathLike, stem: str,
                  cable: CableParams | None = None,
                  clip: ClipParams | None = None) -> ExportPaths:
    """Write the drawing, the sheet and the tables for ``layout`` atomically into ``folder``."""
    files = export_contents_for(layout, stem, cable, clip)
    root = Path(folder)
    written = {name: write_atomic(root / f"{stem}{suffix}", files[name])
               for name, suffix in _SUFFIXES.items()}
    return ExportPaths(written["board.dxf"], written["board.pdf"], written["board.svg"],
                       written["bom.csv"], written["fixtures.csv"])

