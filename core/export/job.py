"""Everything one export draws: the layout, the clip of each fixture, holders, cable, board.

The clip of a fixture is the part its layout records (``clip``); a layout without one gets the
session's clip when that is a catalogue part (or a custom type built from it), else the
catalogue's choice for the cable's diameter (:func:`core.clips.choice.choose_clip`). The
holders ``A0`` and ``AE`` are clips of the fixtures' type, as the routing cell builds them.
The cut length is the routing cell's cable (:func:`core.tasks.route_scene.cable_for`): the
shape's length plus the head and the tail the robots need, in whole cable elements.
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass

from core.clips.catalogue import Catalogue, ClipType, custom_clip, load_catalogue
from core.clips.choice import choose_clip
from core.export.document import ExportSource
from core.export.placement import Placement, board_placements
from core.planning.layout import Layout
from core.sim.cable import CableParams
from core.sim.scene import BoardParams
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import cable_for, wants_end_fixture


@dataclass(frozen=True)
class ExportJob:
    """One export's content.

    Attributes:
        name: Session or file name for the title block.
        layout: The planned layout.
        cable: The cable, cut to length (``length_m`` is the cut length), in SI units.
        placements: ``A0``, the fixtures and ``AE`` (if the cell has it), along the shape.
        board_size_m: The board's (length along x, width along y), origin at its lower-left
            corner, in [m].
        date: The export's date, ISO ``YYYY-MM-DD``.
    """

    name: str
    layout: Layout
    cable: CableParams
    placements: tuple[Placement, ...]
    board_size_m: tuple[float, float]
    date: str

    @property
    def clip_types(self) -> tuple[ClipType, ...]:
        """Every clip type on the board, each once, in order of first use."""
        seen: dict[str, ClipType] = {}
        for p in self.placements:
            seen.setdefault(p.clip.part, p.clip)
        return tuple(seen.values())

    @property
    def cut_length_m(self) -> float:
        """The cable's cut length, in [m]."""
        return self.cable.length_m


def build_job(source: ExportSource, catalogue: Catalogue | None = None,
              date: datetime.date | None = None) -> ExportJob:
    """The export of ``source`` (today's date unless ``date`` is given)."""
    catalogue = catalogue or load_catalogue()
    layout = source.layout
    default = _default_clip(source, catalogue)
    clips = {f.id: catalogue.get(f.clip) if f.clip else default for f in layout.fixtures}
    holder = clips[layout.fixtures[0].id] if layout.fixtures else default
    route = RouteParams(cable=source.cable, clip=holder.params)
    board = BoardParams()
    return ExportJob(
        name=source.name,
        layout=layout,
        cable=cable_for(layout, route),
        placements=board_placements(layout, clips, holder, wants_end_fixture(layout, route),
                                    route.features.turned_start),
        board_size_m=(board.length, board.width),
        date=(date or datetime.datetime.now(datetime.UTC).date()).isoformat(),
    )


def _default_clip(source: ExportSource, catalogue: Catalogue) -> ClipType:
    if source.session_clip is not None:
        for clip in catalogue.clips:
            if clip.params == source.session_clip:
                return clip
        return custom_clip(source.session_clip)
    return choose_clip(catalogue, source.cable.diameter_m)


def cable_type(cable: CableParams) -> str:
    """The cable's type in words: round, its diameter, mass per length and stiffness EI."""
    return (f"round cable {cable.diameter_m * 1e3:.1f} mm, {cable.linear_density_kg_m * 1e3:.0f}"
            f" g/m, EI {cable.bending_stiffness_Nm2:.1e} N m²")


def cable_part(cable: CableParams) -> str:
    """The cable's part name in the bill of materials (by diameter: no vendor part number)."""
    return f"CABLE-{cable.diameter_m * 1e3:.1f}MM"
