"""Run recordings: the ``clipwright.recording/1`` npz schema, its bounded reader and the value.

Viewers and writers for other tools (the standalone HTML replay, Rerun) read
:class:`RunRecording`; core never imports a viewer.
"""

from core.recording.context import RecordingContext
from core.recording.run_recording import RecordedEvent, RunRecording
from core.recording.schema import FIELDS, SCHEMA, RecordingBounds

__all__ = ["FIELDS", "SCHEMA", "RecordedEvent", "RecordingBounds", "RecordingContext",
           "RunRecording"]
