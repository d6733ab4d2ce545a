"""The simulator's clip for a catalogue entry: :class:`core.sim.clip.ClipParams`, built on demand.

The catalogue keeps a clip's simulator parameters as plain numbers (:class:`core.clips.catalogue.
SimClip`), so reading it (``clipwright plan``, the export) does not load MuJoCo. Only code that
simulates, or checks a catalogue against what the simulator builds, imports this module.
"""

from __future__ import annotations

import msgspec

from core.clips.catalogue import SimClip
from core.sim.clip import ClipParams


def clip_params(sim: SimClip) -> ClipParams:
    """The simulator's clip from the catalogue's numbers (ClipParams validates them)."""
    return ClipParams(**msgspec.structs.asdict(sim))


def sim_numbers(params: ClipParams) -> SimClip:
    """The catalogue's plain numbers of a simulator clip (inverse of :func:`clip_params`)."""
    return SimClip(**{name: float(getattr(params, name)) for name in SimClip.__struct_fields__})
