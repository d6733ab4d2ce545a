"""The project's single exception tree.

Every error raised on purpose derives from :class:`ClipwrightError`; its message says what was
wrong and what would have been valid. Command-line front ends print the message and exit 2.
"""

from __future__ import annotations


class ClipwrightError(Exception):
    """Base of every deliberate Clipwright error."""


class InputError(ClipwrightError):
    """A user-supplied file or value is invalid."""


class ShapeError(InputError):
    """A desired shape could not be read or is not a usable open curve."""


class ParameterError(InputError, ValueError):
    """An option or constructor argument is out of its valid range."""


class PlanningError(ClipwrightError):
    """The fixture or motion planner could not produce a result."""


class SceneError(ClipwrightError):
    """A work-cell scene cannot be built from the given layout and parameters."""


class SimulationError(ClipwrightError):
    """The physics simulation failed (diverged, NaN, energy blow-up)."""


class SkillError(ClipwrightError):
    """A manipulation skill reached its Error node or was misused."""


class SessionError(InputError):
    """A saved workbench session is missing, malformed or has an invalid name."""


class RecordingError(InputError):
    """A run recording (npz) is unreadable, of an unknown schema, or beyond its size bounds."""


class PerceptionError(ClipwrightError):
    """The camera image does not show a usable cable (none in view, or too little of it)."""


class SimulationDiverged(SimulationError):
    """The simulation produced NaN or runaway motion; carries the time and the last good state."""

    def __init__(self, message: str, time_s: float, last_state: object) -> None:
        super().__init__(message)
        self.time_s = time_s
        self.last_state = last_state
