"""``fixtures.csv``: where each clip holds the cable and where its base is mounted, in [mm].

Columns ``id,part,hold_x_mm,hold_y_mm,mount_x_mm,mount_y_mm,angle_deg,reason``; distances from
the board's origin corner (its lower-left corner, x along the long edge). One row per planned
fixture in order along the shape, with the holders ``A0`` first and ``AE`` last (reason
``holder``): the installer mounts them too.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from core.export.placement import Placement

COLUMNS: tuple[str, ...] = (
    "id", "part", "hold_x_mm", "hold_y_mm", "mount_x_mm", "mount_y_mm", "angle_deg", "reason",
)
_MM = 1e3


def fixture_table_csv(placements: Sequence[Placement]) -> str:
    """The table's text: a header and one row per placement, mm to 0.01 mm, degrees to 0.01."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for p in placements:
        hold, mount = p.hold_xy_m * _MM, p.mount_xy_m * _MM
        writer.writerow([p.id, p.clip.part, f"{hold[0]:.2f}", f"{hold[1]:.2f}",
                         f"{mount[0]:.2f}", f"{mount[1]:.2f}", f"{p.angle_deg:.2f}", p.reason])
    return out.getvalue()
