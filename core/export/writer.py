"""Write one export: ``board.dxf``, ``board.pdf``, ``bom.csv`` and ``fixtures.csv`` in a folder.

Every file is built in memory first and the DXF is audited; only then are the four files
written, each atomically, so a failed export leaves the folder as it was.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

from core.atomic import write_atomic
from core.errors import ClipwrightError
from core.export.bom import bom_csv
from core.export.dxf_writer import build_dxf, drawing_extent_mm, dxf_text
from core.export.fixture_table import fixture_table_csv
from core.export.job import ExportJob
from core.export.pdf_tiler import pdf_bytes
from core.export.tiles import TileGrid, tile_grid

FILES: tuple[str, ...] = ("board.dxf", "board.pdf", "bom.csv", "fixtures.csv")


class ExportFiles(NamedTuple):
    """The files an export wrote, and the PDF's tile grid."""

    dxf: Path
    pdf: Path
    bom: Path
    fixtures: Path
    grid: TileGrid


def export_contents(job: ExportJob, paper: str = "A4") -> tuple[dict[str, bytes], TileGrid]:
    """The four files' bytes by name, and the PDF's tile grid.

    Raises:
        ClipwrightError: ezdxf's audit found errors in the drawing (a bug, never user input).
    """
    doc = build_dxf(job)
    auditor = doc.audit()
    if auditor.has_errors:
        raise ClipwrightError(f"the DXF drawing failed ezdxf's audit: "
                              f"{'; '.join(str(e.message) for e in auditor.errors[:3])}")
    extent = drawing_extent_mm(job)
    grid = tile_grid(extent, paper)
    contents = {
        "board.dxf": dxf_text(doc).encode(),
        "board.pdf": pdf_bytes(doc, job, grid),
        "bom.csv": bom_csv(job).encode(),
        "fixtures.csv": fixture_table_csv(job.placements).encode(),
    }
    return contents, grid


def write_export(job: ExportJob, out_dir: str | os.PathLike, paper: str = "A4") -> ExportFiles:
    """Build everything, then write the four files into ``out_dir`` (created if missing)."""
    contents, grid = export_contents(job, paper)
    root = Path(out_dir)
    paths = [write_atomic(root / name, contents[name]) for name in FILES]
    return ExportFiles(*paths, grid=grid)
