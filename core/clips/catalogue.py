"""The clip catalogue: clip types with part numbers, sizes and the simulator's clip parameters.

``assets/clips/catalogue.json`` (schema ``clipwright.clips/1``) lists the clip types in order of
preference. Each entry gives the part number, the cable diameters it takes, the seat and base
sizes and the hold depth in [mm] (the drawing's units), and the simulator's
:class:`core.sim.clip.ClipParams` field by field in SI units, kept here as plain numbers
(:class:`SimClip`) so that reading the catalogue does not load the simulator. Where a clip is
simulated, :attr:`ClipType.params` builds the ClipParams (:mod:`core.clips.sim_clip`, imported
on first use). With ``check_simulated`` (the default) :func:`load_catalogue` also checks the
sizes against what the simulator builds from those parameters, so the drawing and the
simulated clip are the same part; ``clipwright plan``, which records only a part number,
reads the catalogue without that check.

A clip's *mount point* is the middle of its mouth: the origin of the simulator's clip frame.
The cable is held :attr:`ClipType.hold_depth_m` behind it, against the opening direction u;
the base stands behind the mouth (:meth:`ClipType.base_extent_u_m`).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import msgspec

from core.errors import InputError

if TYPE_CHECKING:
    from core.sim.clip import ClipParams

SCHEMA = "clipwright.clips/1"
#: The bundled catalogue.
CATALOGUE_PATH = Path(__file__).resolve().parents[2] / "assets" / "clips" / "catalogue.json"
_MM = 1e-3
#: Largest mismatch between a catalogue size and the simulated clip's, in [m].
_SIZE_TOLERANCE_M = 1e-5


class SimClip(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """``sim``: every :class:`core.sim.clip.ClipParams` field, required, a number (SI units).

    The same names as ClipParams' fields (a test checks they match); their meaning and
    validation are ClipParams'.
    """

    depth_m: float
    entry_gap_m: float
    jaw_stiffness_N_m: float
    retention_N: float
    platform_height_m: float
    friction: float
    cable_diameter_m: float
    width_m: float
    lip_radius_m: float
    seat_clearance_m: float
    jaw_mass_kg: float
    jaw_damping_ratio: float
    contact_timeconst_s: float


class _Range(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    min: float
    max: float


class _Seat(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    depth: float
    width: float
    height: float


class _Base(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    length: float
    width: float
    height: float


class _Entry(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    part: str
    name: str
    description: str
    cable_diameter_mm: _Range
    seat_mm: _Seat
    base_mm: _Base
    hold_depth_mm: float
    sim: SimClip


class _Document(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    schema: str
    clips: list[_Entry]
    about: str = ""


@dataclass(frozen=True)
class ClipType:
    """One catalogue entry: a clip part, its sizes and its simulated parameters.

    Attributes:
        part: Part number (unique in the catalogue).
        name: Short name for drawings and tables.
        description: One line for the bill of materials.
        cable_diameter_min_m: Smallest cable diameter the clip takes, in [m].
        cable_diameter_max_m: Largest cable diameter the clip takes, in [m].
        seat_m: Seat (depth along -u, width along the cable, height), in [m].
        base_m: Base (length along u, width along the cable, height), in [m].
        hold_depth_m: How far behind the mount point the cable is held, in [m].
        sim: The simulator's clip parameters as plain numbers; :attr:`params` builds them.
    """

    part: str
    name: str
    description: str
    cable_diameter_min_m: float
    cable_diameter_max_m: float
    seat_m: tuple[float, float, float]
    base_m: tuple[float, float, float]
    hold_depth_m: float
    sim: SimClip

    @functools.cached_property
    def params(self) -> ClipParams:
        """The simulator's clip (imports the simulator's clip module on first use)."""
        from core.clips.sim_clip import clip_params  # noqa: PLC0415  (MuJoCo: only to simulate)

        return clip_params(self.sim)

    def takes(self, diameter_m: float) -> bool:
        """Whether a cable of ``diameter_m`` [m] fits this clip."""
        return self.cable_diameter_min_m <= diameter_m <= self.cable_diameter_max_m

    def base_extent_u_m(self) -> tuple[float, float]:
        """Where the base lies along u from the mount point: (back, front), in [m].

        The base runs from behind the back wall to the front of the mouth's wall.
        """
        wall = self.params.outer_half_width_m - self.params.width_m / 2
        return -(self.params.depth_m + wall), wall


@dataclass(frozen=True)
class Catalogue:
    """The clip types, in order of preference, and the file they came from."""

    clips: tuple[ClipType, ...]
    source: str

    @property
    def parts(self) -> tuple[str, ...]:
        """Every part number, in catalogue order."""
        return tuple(c.part for c in self.clips)

    def get(self, part: str) -> ClipType:
        """The clip type ``part``; raises InputError naming the valid parts."""
        for clip in self.clips:
            if clip.part == part:
                return clip
        raise InputError(f"unknown clip part {part!r}; the catalogue {self.source} has "
                         f"{', '.join(self.parts)}")


def load_catalogue(path: str | os.PathLike = CATALOGUE_PATH,
                   check_simulated: bool = True) -> Catalogue:
    """Read and check a clip catalogue; every error is one line naming the file and field.

    Args:
        path: The catalogue file.
        check_simulated: Also build every entry's simulator clip and check the stated sizes
            against it (imports the simulator); without it, types, part numbers and the
            diameter range are checked.
    """
    p = Path(path)
    try:
        doc = msgspec.json.decode(p.read_bytes(), type=_Document)
    except FileNotFoundError:
        raise InputError(f"{p}: no such clip catalogue") from None
    except msgspec.DecodeError as exc:  # ValidationError included: it names the field
        raise InputError(f"{p}: {exc}") from None
    if doc.schema != SCHEMA:
        raise InputError(f"{p}: schema must be {SCHEMA!r}, got {doc.schema!r}")
    if not doc.clips:
        raise InputError(f"{p}: `$.clips` lists no clip types")
    clips = tuple(_clip_type(entry, f"{p}: `$.clips[{k}]", check_simulated)
                  for k, entry in enumerate(doc.clips))
    parts = [c.part for c in clips]
    duplicates = sorted({part for part in parts if parts.count(part) > 1})
    if duplicates:
        raise InputError(f"{p}: part numbers must be unique; repeated: {', '.join(duplicates)}")
    return Catalogue(clips, str(p))


def _clip_type(entry: _Entry, where: str, check_simulated: bool) -> ClipType:
    if not entry.part.strip():
        raise InputError(f"{where}.part`: the part number is empty")
    d = entry.cable_diameter_mm
    clip = ClipType(
        part=entry.part, name=entry.name, description=entry.description,
        cable_diameter_min_m=d.min * _MM, cable_diameter_max_m=d.max * _MM,
        seat_m=(entry.seat_mm.depth * _MM, entry.seat_mm.width * _MM,
                entry.seat_mm.height * _MM),
        base_m=(entry.base_mm.length * _MM, entry.base_mm.width * _MM,
                entry.base_mm.height * _MM),
        hold_depth_m=entry.hold_depth_mm * _MM, sim=entry.sim,
    )
    sim = entry.sim
    low, high = clip.cable_diameter_min_m, clip.cable_diameter_max_m
    seat = sim.cable_diameter_m + sim.seat_clearance_m  # ClipParams.seat_height_m
    if not sim.entry_gap_m < low <= high <= seat:
        raise InputError(
            f"{where}.cable_diameter_mm`: [{low / _MM:g}, {high / _MM:g}] mm must lie above the "
            f"mouth's {sim.entry_gap_m / _MM:g} mm gap and within the {seat / _MM:g} mm "
            f"seat, min <= max")
    if check_simulated:
        try:
            clip.params  # noqa: B018  (builds and validates the simulator's clip)
        except InputError as exc:
            raise InputError(f"{where}.sim`: {exc}") from None
        _check_sizes(clip, where)
    return clip


def simulated_sizes(clip: ClipType) -> dict[str, float]:
    """What the simulator builds from ``clip.params``, keyed by catalogue field, in [m]."""
    p = clip.params
    back, front = clip.base_extent_u_m()
    return {
        "seat_mm.depth": p.depth_m, "seat_mm.width": p.width_m, "seat_mm.height": p.seat_height_m,
        "base_mm.length": front - back, "base_mm.width": 2 * p.outer_half_width_m,
        "base_mm.height": p.platform_height_m, "hold_depth_mm": p.hold_depth_m,
    }


def _check_sizes(clip: ClipType, where: str) -> None:
    stated = {
        "seat_mm.depth": clip.seat_m[0], "seat_mm.width": clip.seat_m[1],
        "seat_mm.height": clip.seat_m[2], "base_mm.length": clip.base_m[0],
        "base_mm.width": clip.base_m[1], "base_mm.height": clip.base_m[2],
        "hold_depth_mm": clip.hold_depth_m,
    }
    for key, built in simulated_sizes(clip).items():
        if abs(stated[key] - built) > _SIZE_TOLERANCE_M:
            raise InputError(f"{where}.{key}`: {stated[key] / _MM:g} mm, but the simulated clip "
                             f"(`sim`) is {built / _MM:g} mm")


def custom_clip(params: ClipParams, part: str = "CUSTOM") -> ClipType:
    """A clip type for simulator parameters that match no catalogue entry (a session's own).

    Its sizes are what the simulator builds; it takes cables from just above the mouth's gap
    to the seat's height.
    """
    wall = params.outer_half_width_m - params.width_m / 2
    return ClipType(
        part=part, name=f"custom clip, {params.depth_m / _MM:g} mm seat",
        description=f"clip not in the catalogue: {params.depth_m / _MM:g} mm seat for "
                    f"{params.cable_diameter_m / _MM:g} mm cable (the session's clip settings)",
        cable_diameter_min_m=params.entry_gap_m + 1e-6,
        cable_diameter_max_m=params.seat_height_m,
        seat_m=(params.depth_m, params.width_m, params.seat_height_m),
        base_m=(params.depth_m + 2 * wall, 2 * params.outer_half_width_m,
                params.platform_height_m),
        hold_depth_m=params.hold_depth_m, sim=_sim_numbers(params))


def _sim_numbers(params: ClipParams) -> SimClip:
    from core.clips.sim_clip import sim_numbers  # noqa: PLC0415  (the caller has ClipParams)

    return sim_numbers(params)
