"""``bom.csv``: the bill of materials of one board.

Columns ``item,part,description,quantity,unit``: one row per clip part of the planned fixtures
(its count, ``pcs``), one per holder part (``A0`` and ``AE``), and the cable, its quantity the
cut length in [mm] (:attr:`core.export.job.ExportJob.cut_length_m`).
"""

from __future__ import annotations

import csv
import io
from typing import NamedTuple

from core.export.job import ExportJob, cable_part, cable_type

COLUMNS: tuple[str, ...] = ("item", "part", "description", "quantity", "unit")


class BomRow(NamedTuple):
    """One line of the bill of materials."""

    item: int
    part: str
    description: str
    quantity: int
    unit: str


def bom_rows(job: ExportJob) -> tuple[BomRow, ...]:
    """Clip parts (fixtures), holder parts, then the cable."""
    rows: list[BomRow] = []
    for holders in (False, True):
        group = [p for p in job.placements if p.is_holder == holders]
        for clip in dict.fromkeys(p.clip for p in group):
            ids = [p.id for p in group if p.clip == clip]
            what = "holder" if holders else "clip"
            rows.append(BomRow(len(rows) + 1, clip.part,
                               f"{what} {' '.join(ids)}: {clip.description}",
                               len(ids), "pcs"))
    shape_mm = job.layout.length * 1e3
    cut_mm = job.cut_length_m * 1e3
    rows.append(BomRow(
        len(rows) + 1, cable_part(job.cable),
        f"{cable_type(job.cable)}; cut length = shape {shape_mm:.0f} mm + head and tail "
        f"{cut_mm - shape_mm:.0f} mm", round(cut_mm), "mm"))
    return tuple(rows)


def bom_csv(job: ExportJob) -> str:
    """The bill of materials as CSV text."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    writer.writerows(bom_rows(job))
    return out.getvalue()
