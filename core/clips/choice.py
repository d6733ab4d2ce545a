"""Which clip type a layout gets: by the cable's diameter, or the part the user names."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import TYPE_CHECKING

from core.clips.catalogue import Catalogue, ClipType, load_catalogue
from core.errors import InputError, SceneError
from core.planning.layout import Layout
from core.validate import positive

if TYPE_CHECKING:
    from core.sim.clip import ClipParams

_MM = 1e3
DEFAULT_CABLE_DIAMETER_M = 0.004
"""The simulated cable's diameter (:class:`core.sim.cable.CableParams`' default; a test checks
they agree): the clip is chosen for it when the user names no diameter."""


def choose_clip(catalogue: Catalogue, cable_diameter_m: float,
                part: str | None = None) -> ClipType:
    """The clip type for a cable of ``cable_diameter_m`` [m]: ``part`` if given, else by size.

    Without ``part``, the first catalogue entry (the catalogue is in order of preference) whose
    diameter range holds the cable is taken. A named ``part`` must exist and take the cable too:
    a clip for another diameter would not hold it.

    Raises:
        InputError: ``part`` is unknown or does not take the cable, or no clip takes the cable;
            the message lists the parts and their ranges.
    """
    diameter = positive("cable diameter", cable_diameter_m)
    if part is not None:
        clip = catalogue.get(part)
        if not clip.takes(diameter):
            raise InputError(f"clip {part} takes cables of {_range(clip)}, not "
                             f"{diameter * _MM:g} mm; {_offer(catalogue)}")
        return clip
    for clip in catalogue.clips:
        if clip.takes(diameter):
            return clip
    raise InputError(f"no clip in {catalogue.source} takes a {diameter * _MM:g} mm cable; "
                     f"{_offer(catalogue)}")


def with_clip(layout: Layout, part: str) -> Layout:
    """``layout`` with every fixture recording clip ``part``."""
    fixtures = tuple(dataclasses.replace(f, clip=part) for f in layout.fixtures)
    return dataclasses.replace(layout, fixtures=fixtures)


def recorded_part(fixtures: Iterable[object]) -> str | None:
    """The clip part the fixtures record (their ``clip``), None if none records one.

    Raises:
        SceneError: The fixtures record different parts: a cell is built with one clip type.
    """
    parts = sorted({part for f in fixtures if (part := getattr(f, "clip", None))})
    if len(parts) > 1:
        raise SceneError(f"the layout's fixtures record different clip parts {parts}; the "
                         f"simulated cell is built with one clip type")
    return parts[0] if parts else None


def layout_clip(fixtures: Iterable[object], default: ClipParams,
                catalogue: Catalogue | None = None) -> ClipParams:
    """The simulator's clip for a layout: its recorded part's, else ``default``."""
    part = recorded_part(fixtures)
    if part is None:
        return default
    return (catalogue or load_catalogue()).get(part).params


def _range(clip: ClipType) -> str:
    return f"{clip.cable_diameter_min_m * _MM:g}-{clip.cable_diameter_max_m * _MM:g} mm"


def _offer(catalogue: Catalogue) -> str:
    return "parts: " + ", ".join(f"{c.part} ({_range(c)})" for c in catalogue.clips)
