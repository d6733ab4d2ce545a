"""The simulated routing run, streamed: :class:`core.tasks.routing.Router` on the planned layout.

The run's thread builds the router's cell from the current layout (its fixtures plus the
assistive fixture ``A0`` at the shape's start) with the session's cable and clip, publishes that
layout, and routes. The router samples its cell through its recorder every tick; the recorder
here is a :class:`core.tasks.recording.Recorder` that also streams: it hands the source a frame
at each sample it takes (``frame_rate_hz`` of simulated time), at each change of node, and at
least ``min_frames_per_s`` per wall second; a change of node ends a primitive (the source
pauses there after a Step). The router's events go to the source's event log as they happen.

Each frame's status: while a clip-fixing skill runs, its own DLO status (T, C) and f_u along
its clip's opening; in the other phases (shape tracking, grasp, align, release) there is no
skill status, so T = C = 0 and f_u is along the opening of the next clip still empty. The clip
states are the cell's own. The force is the leader's wrench estimate, which is what the skill
reads (the routing plant adds no noise unless its ``force_noise_N`` is set).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from core import validate
from core.planning.layout import Layout
from core.sim.cable import CableParams
from core.sim.cell_state import CellState
from core.sim.clip import ClipParams
from core.skills import opening_force_N
from core.tasks.recording import Recorder
from core.tasks.route_params import RouteParams
from core.tasks.route_scene import ASSIST_ID
from core.tasks.routing import Router, RouteResult
from workbench.overhead_camera import CameraFeed
from workbench.recording import Frame
from workbench.run_source import FrameProducer, RunControl
from workbench.status_trace import StatusSample

ROUTING_RUN = "routing (simulated, planned layout)"


@dataclass(frozen=True)
class RouteRunConfig:
    """What the streamed routing run depends on.

    Attributes:
        route: The router's options (cable, clip, skill, speeds, perception).
        frame_rate_hz: Frames per simulated second (plus one at every node change); it is
            also the rate of the router's own recording.
        min_frames_per_s: Frames per wall second at least, however slow the simulator is.
    """

    route: RouteParams = field(default_factory=RouteParams)
    frame_rate_hz: float = 50.0
    min_frames_per_s: float = 25.0

    def __post_init__(self) -> None:
        validate.at_least("frame_rate_hz", self.frame_rate_hz, 30.0)
        validate.positive("min_frames_per_s", self.min_frames_per_s)
        object.__setattr__(self, "route", self.route.replace(record_rate_hz=self.frame_rate_hz))

    @classmethod
    def for_session(cls, cable: CableParams, clip: ClipParams, **changes: object) -> RouteRunConfig:
        """The router's defaults with the session's cable and clip (``changes``: other fields)."""
        return cls(route=RouteParams(cable=cable, clip=clip), **changes)


def routing_producer(layout: Layout, config: RouteRunConfig | None = None) -> FrameProducer:
    """The producer of one routing run through ``layout``'s fixtures (module docstring)."""
    config = config or RouteRunConfig()

    def produce(control: RunControl) -> None:
        control.publish_phase(f"building the cell for {len(layout.fixtures)} fixtures")
        router = Router(layout, config.route, record=True)
        recorder = StreamingRecorder(config, router, control)
        router.recorder = recorder
        control.publish_layout(router.scene.layout)
        try:
            result = router.run()
        finally:
            recorder.close()
        control.publish_summary(route_summary(result))

    return produce


def route_summary(result: RouteResult) -> str:
    """One line: fixtures clipped, shape error, simulated and wall time."""
    error = result.shape_error
    return (
        f"{sum(result.clipped)}/{result.fixtures} fixtures clipped, shape error mean "
        f"{error.mean_m * 1000:.1f} mm (max {error.max_m * 1000:.1f} mm); "
        f"{result.sim_time_s:.1f} s simulated in {result.wall_time_s:.1f} s"
    )


class StreamingRecorder(Recorder):
    """The router's recorder, also handing frames to the run's source (module docstring).

    Args:
        config: The sampling and streaming rates.
        router: The router whose cell is sampled (its skill runs give the status).
        control: The source the frames go to.
    """

    def __init__(self, config: RouteRunConfig, router: Router, control: RunControl) -> None:
        super().__init__(config.frame_rate_hz)
        self._wall_period_s = 1.0 / config.min_frames_per_s
        self._next_wall_s = 0.0
        self._router = router
        self._control = control
        self._node: str | None = None
        self._emitted_at: float | None = None
        self._events_sent = 0
        self._camera = CameraFeed(router.cell.model)
        fixtures = router.scene.layout.fixtures
        self._openings = {f.id: np.array([*f.opening, 0.0]) for f in fixtures}

    def sample(self, state: CellState, node: str, q_fingers: dict[str, np.ndarray]) -> None:
        """Record ``state`` when due, and stream it then or when the node changed."""
        before = len(self)
        super().sample(state, node, q_fingers)
        self._send_events()
        if self._emitted_at is not None and state.time_s <= self._emitted_at:
            return  # a state already streamed, sampled again: a new node shows at the next tick
        changed = self._node is not None and node != self._node
        due = len(self) > before or time.perf_counter() >= self._next_wall_s
        if not due and not changed and self._node is not None:
            return
        self._node = node
        self._emitted_at = state.time_s
        self._next_wall_s = time.perf_counter() + self._wall_period_s
        frame = Frame.from_cell_state(state, node, q_fingers)
        self._control.emit(frame, self._status(state))
        self._camera.serve(self._control, self._router.cell.data)
        if changed:
            self._control.primitive_done()

    def close(self) -> None:
        """Send the last events; free the camera (in the run's thread, which made it)."""
        self._send_events()
        self._camera.close()

    def _send_events(self) -> None:
        """The router's events since the last call, to the event log."""
        events = self._router.events
        while self._events_sent < len(events):
            self._control.publish_event(events[self._events_sent].to_dict())
            self._events_sent += 1

    def _status(self, state: CellState) -> StatusSample:
        force = np.asarray(state.leader.wrench_estimate[:3])
        seated = tuple(c.state == "seated" for c in state.clips)
        pending = [c.name for c in state.clips if c.state != "seated" and c.name != ASSIST_ID]
        runs = self._router.skill_runs
        skill = runs[-1] if runs and not runs[-1].done else None
        status = skill.status if skill is not None else None
        if skill is not None:
            f_u = opening_force_N(skill.task, force)
        else:
            f_u = float(force @ self._openings[pending[0]]) if pending else 0.0
        return StatusSample(
            t=state.time_s,
            f_u=f_u,
            f_norm=float(np.linalg.norm(force)),
            tensity=bool(status is not None and status.tensity),
            contact=bool(status is not None and status.contact),
            active=pending[0] if pending else "",
            seated=seated,
        )
