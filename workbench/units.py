"""One unit system in the workbench's text: lengths in mm, areas (J_s) in cm^2.

The planner and the loaders speak SI (m, m^2) in their messages and warnings; the panels show
mm and cm^2. :func:`panel_units` rewrites every ``<number> m`` and ``<number> m^2`` (also a range
``<lo>..<hi> m``) of a message into the panel's units, so a warning, an error and the slider
beside it use the same numbers. Other units (kg/m, N m^2, s) are left as they are.
"""

from __future__ import annotations

import re

_NUMBER = r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
_QUANTITY = re.compile(
    rf"(?<![\w.])(?P<lo>{_NUMBER})(?:\.\.(?P<hi>{_NUMBER}))? ?(?P<unit>m\^2|m²|m)(?![\w/^²])"
)
#: Unit → (panel unit, factor from it).
_PANEL = {"m": ("mm", 1e3), "m^2": ("cm²", 1e4), "m²": ("cm²", 1e4)}


def panel_units(text: str) -> str:
    """``text`` with lengths in mm and areas in cm^2 (see the module docstring)."""

    def convert(match: re.Match) -> str:
        unit, factor = _PANEL[match["unit"]]
        lo = _number(float(match["lo"]) * factor)
        if match["hi"] is None:
            return f"{lo} {unit}"
        return f"{lo}..{_number(float(match['hi']) * factor)} {unit}"

    return _QUANTITY.sub(convert, text)


def _number(value: float) -> str:
    """Four significant digits, no trailing zeros (12.5, 0.01, 2000)."""
    return f"{value:.4g}"
