"""``board.dxf``: the board drawn 1:1 in millimetres through ezdxf.

Layers: ``BOARD`` (the outline, origin at its lower-left corner), ``CABLE`` (the desired path,
an open polyline), ``CLIPS`` (one block per clip type, named by its part number, inserted at
each clip's mount point, rotated so the block's +x is the opening u, with an ``ID`` attribute
holding the fixture id), ``HOLDERS`` (the same blocks for ``A0`` and ``AE``), ``DIMS`` (each
mount point's x and y as ordinate dimensions from the origin corner, leaders to the nearer
edge; the board's size) and ``TEXT`` (upright ids and the title block). ``$INSUNITS`` is 4
(millimetres).
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import ezdxf
import numpy as np
from ezdxf import units
from ezdxf.enums import TextEntityAlignment

from core.clips.catalogue import ClipType
from core.export.job import ExportJob
from core.export.placement import Placement
from core.export.title_block import title_lines

LAYERS: dict[str, tuple[int, int]] = {  # name -> (AutoCAD colour index, lineweight [0.01 mm])
    "BOARD": (7, 50), "CABLE": (5, 35), "CLIPS": (1, 25), "HOLDERS": (6, 25), "DIMS": (8, 13),
    "TEXT": (7, 18),
}
ID_TAG = "ID"
TEXT_HEIGHT_MM = 3.5
DIM_TEXT_MM = 2.5
#: Gap between the board's edge and the ordinate dimensions' text, in [mm].
ORDINATE_GAP_MM = 6.0
#: Where the board's size is dimensioned, outside the ordinates, in [mm].
SIZE_DIM_MM = 32.0
#: Top of the title block below the board, in [mm].
TITLE_TOP_MM = -44.0
TITLE_LINE_MM = 6.0
#: How far a clip's outline, arrow and label reach from its mount point, in [mm].
_CLIP_REACH_MM = 30.0
_MM = 1e3


def build_dxf(job: ExportJob):
    """The drawing as an ``ezdxf`` document (R2010), audited by the caller."""
    doc = ezdxf.new("R2010", setup=True)
    doc.units = units.MM
    doc.header["$MEASUREMENT"] = 1
    for name, (colour, lineweight) in LAYERS.items():
        doc.layers.add(name, color=colour, lineweight=lineweight)
    msp = doc.modelspace()
    length, width = (v * _MM for v in job.board_size_m)
    msp.add_lwpolyline([(0, 0), (length, 0), (length, width), (0, width)], close=True,
                       dxfattribs={"layer": "BOARD"})
    msp.add_lwpolyline((job.layout.points * _MM).tolist(), dxfattribs={"layer": "CABLE"})
    for clip in job.clip_types:
        _define_block(doc, clip)
    for p in job.placements:
        _insert(msp, p)
    _dimensions(msp, job.placements, length, width)
    _title_block(msp, title_lines(job), length)
    return doc


def dxf_text(doc) -> str:
    """The document's DXF text."""
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue()


def _define_block(doc, clip: ClipType) -> None:
    """Block ``clip.part`` in the clip's frame: +x the opening u, y along the cable, mm."""
    block = doc.blocks.new(name=clip.part)
    back, front = (v * _MM for v in clip.base_extent_u_m())
    half = clip.base_m[1] * _MM / 2
    depth, seat_half = clip.params.depth_m * _MM, clip.seat_m[1] * _MM / 2
    hold = clip.hold_depth_m * _MM
    block.add_lwpolyline([(back, -half), (front, -half), (front, half), (back, half)],
                         close=True)
    block.add_lwpolyline([(-depth, -seat_half), (0, -seat_half), (0, seat_half),
                          (-depth, seat_half)], close=True)
    block.add_line((-hold, -half - 3), (-hold, half + 3), dxfattribs={"linetype": "DASHED"})
    block.add_line((-2, 0), (2, 0))
    block.add_line((0, -2), (0, 2))
    tip = front + 8.0
    block.add_line((front, 0), (tip - 2.5, 0))
    block.add_solid([(tip, 0), (tip - 2.5, -1.0), (tip - 2.5, 1.0)])
    block.add_attdef(ID_TAG, (back - 1.0, 0), dxfattribs={
        "height": TEXT_HEIGHT_MM, "flags": 1, "prompt": "fixture id"})  # invisible


def _insert(msp, p: Placement) -> None:
    x, y = (p.mount_xy_m * _MM).tolist()
    layer = "HOLDERS" if p.is_holder else "CLIPS"
    ref = msp.add_blockref(p.clip.part, (x, y), dxfattribs={"layer": layer,
                                                             "rotation": p.angle_deg})
    ref.add_auto_attribs({ID_TAG: p.id})
    back = p.clip.base_extent_u_m()[0] * _MM - 2.5 * TEXT_HEIGHT_MM / 2
    label = (x + back * p.opening[0], y + back * p.opening[1])
    msp.add_text(p.id, height=TEXT_HEIGHT_MM, dxfattribs={"layer": "TEXT"}).set_placement(
        label, align=TextEntityAlignment.MIDDLE_CENTER)


def _dimensions(msp, placements: Sequence[Placement], length: float, width: float) -> None:
    """Ordinates of every mount point from the origin corner, and the board's size."""
    override = {"dimlfac": 1.0, "dimtxt": DIM_TEXT_MM, "dimdec": 1, "dimasz": 2.0,
                "dimexo": 1.0, "dimexe": 1.0, "dimgap": 0.6, "dimzin": 0,
                "dimclrd": LAYERS["DIMS"][0], "dimclre": LAYERS["DIMS"][0],
                "dimclrt": LAYERS["DIMS"][0], "dimlwd": LAYERS["DIMS"][1],
                "dimlwe": LAYERS["DIMS"][1]}
    attribs = {"layer": "DIMS"}
    for p in placements:
        x, y = (p.mount_xy_m * _MM).tolist()
        to_y = width + ORDINATE_GAP_MM if y > width / 2 else -ORDINATE_GAP_MM
        to_x = length + ORDINATE_GAP_MM if x > length / 2 else -ORDINATE_GAP_MM
        msp.add_ordinate_x_dim((x, y), (0, to_y - y), origin=(0, 0), override=override,
                               dxfattribs=attribs).render()
        msp.add_ordinate_y_dim((x, y), (to_x - x, 0), origin=(0, 0), override=override,
                               dxfattribs=attribs).render()
    msp.add_linear_dim(base=(0, -SIZE_DIM_MM), p1=(0, 0), p2=(length, 0),
                       override={**override, "dimdec": 0}, dxfattribs=attribs).render()
    msp.add_linear_dim(base=(-SIZE_DIM_MM, 0), p1=(0, 0), p2=(0, width), angle=90,
                       override={**override, "dimdec": 0}, dxfattribs=attribs).render()
    msp.add_text("origin (0, 0)", height=DIM_TEXT_MM, dxfattribs={
        "layer": "DIMS", "insert": (1.5, 1.5)})


def _title_block(msp, lines: Sequence[tuple[str, str]], length: float) -> None:
    """The title block under the board: a frame, labels and values."""
    height = TITLE_LINE_MM * (len(lines) + 0.5)
    bottom = TITLE_TOP_MM - height
    msp.add_lwpolyline([(0, bottom), (length, bottom), (length, TITLE_TOP_MM),
                        (0, TITLE_TOP_MM)], close=True, dxfattribs={"layer": "TEXT"})
    msp.add_line((30, bottom), (30, TITLE_TOP_MM), dxfattribs={"layer": "TEXT"})
    for k, (label, value) in enumerate(lines):
        y = TITLE_TOP_MM - TITLE_LINE_MM * (k + 1)
        msp.add_text(label, height=3.0, dxfattribs={"layer": "TEXT", "insert": (2, y)})
        msp.add_text(value, height=3.0, dxfattribs={"layer": "TEXT", "insert": (32, y)})


def drawing_extent_mm(job: ExportJob) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of everything drawn, in [mm]: the area the PDF tiles."""
    length, width = (v * _MM for v in job.board_size_m)
    lines = len(title_lines(job))
    bottom = TITLE_TOP_MM - TITLE_LINE_MM * (lines + 0.5)
    reach = ORDINATE_GAP_MM + 6.5 * DIM_TEXT_MM  # the ordinates' text beyond the edge
    drawn = np.vstack([job.layout.points, *(p.mount_xy_m for p in job.placements)]) * _MM
    low, high = drawn.min(axis=0) - _CLIP_REACH_MM, drawn.max(axis=0) + _CLIP_REACH_MM
    return (float(min(-SIZE_DIM_MM - 2 * DIM_TEXT_MM, low[0])), float(min(bottom - 2.0, low[1])),
            float(max(length + reach, high[0])), float(max(width + reach, high[1])))
