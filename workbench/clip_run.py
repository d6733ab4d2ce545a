"""The simulated clip-fixing run, streamed: the clip experiment's cell and one of its strategies.

The run's thread prepares the experiment's start (:func:`core.experiments.clip_setup.
prepare_clip_setup`: both arms grasp a short cable either side of one clip at the board centre),
then runs the experiment's strategy (:mod:`core.experiments.strategies`: the contact-aware skill,
or the motion-only baseline, position-controlled from its move on) on the cell through
:class:`core.skills.cell_plant.CellPlant`, one primitive per
:meth:`core.skills.runner.SkillRunner.step_primitive`, telling the source after each (it pauses
there after a Step). When the skill has ended the arms hold for the experiment's ``settle_s``.

Frames are taken every ``1 / frame_rate_hz`` of simulated time, at every node change, and at
least ``min_frames_per_s`` per wall second (the simulator is slower than real time). Each
carries the skill's own status, not a re-estimate: f_u and |f| of the force the skill read that
tick, its DLO status T and C, and the cell's clip states. The run's cell is built from the
session's clip and cable material (cut to the experiment's short piece); its one-fixture layout
is published, so the scene shows the clip actually simulated.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from core import validate
from core.experiments.clip_setup import prepare_clip_setup
from core.experiments.clip_test import ClipTestConfig
from core.sim.cable import CableParams
from core.sim.cell_state import CellState
from core.sim.clip import ClipParams
from core.skills import CONTACT_AWARE, MOTION_ONLY, SkillRunner, opening_force_N
from core.skills.cell_plant import CellPlant
from core.skills.interface import ArmCommands, Measurement
from workbench.overhead_camera import CameraFeed
from workbench.recording import Frame
from workbench.run_source import FrameProducer, RunControl
from workbench.status_trace import StatusSample

CLIP_FIXING_RUN = "clip fixing (simulated, contact-aware skill)"
MOTION_ONLY_RUN = "clip fixing (simulated, motion-only baseline)"
#: The run offered under each name, by the experiment's strategy name.
RUN_STRATEGIES = {CLIP_FIXING_RUN: CONTACT_AWARE, MOTION_ONLY_RUN: MOTION_ONLY}


@dataclass(frozen=True)
class ClipRunConfig:
    """What the streamed clip-fixing run depends on.

    Attributes:
        experiment: The clip experiment's cell, skill, plant, seat margin and settle time.
        strategy: The experiment's strategy to run (``contact_aware`` or ``motion_only``).
        frame_rate_hz: Frames per simulated second (plus one at every node change).
        min_frames_per_s: Frames per wall second at least, however slow the simulator is,
            so that the browser's view stays fluid.
    """

    experiment: ClipTestConfig = field(default_factory=ClipTestConfig)
    strategy: str = CONTACT_AWARE
    frame_rate_hz: float = 100.0
    min_frames_per_s: float = 25.0

    def __post_init__(self) -> None:
        validate.positive("frame_rate_hz", self.frame_rate_hz)
        validate.positive("min_frames_per_s", self.min_frames_per_s)
        self.experiment.strategy(self.strategy)  # raises ParameterError for an unknown one

    @classmethod
    def quick(cls, **changes: object) -> ClipRunConfig:
        """A shorter run (about 5 s on 2 cores) for tests and demos, at 50 frames/s.

        The cable starts 2 mm from the lips instead of 4 mm, the leader approaches at 2 cm/s
        instead of 1 cm/s, and the settles after the grasp and the skill are halved.
        """
        base = ClipTestConfig()
        setup = dataclasses.replace(base.setup, standoff_m=0.002, settle_s=base.setup.settle_s / 2)
        skill = base.skill.replace(approach_speed_m_s=2 * base.skill.approach_speed_m_s)
        experiment = dataclasses.replace(
            base, setup=setup, skill=skill, settle_s=base.settle_s / 2
        )
        return cls(**{"experiment": experiment, "frame_rate_hz": 50.0, **changes})

    @classmethod
    def for_session(cls, cable: CableParams, clip: ClipParams, **changes: object) -> ClipRunConfig:
        """The experiment with the session's clip and cable material.

        The cable keeps the experiment's short length and element count (its grasps are placed
        on that piece); radius, density, stiffness and friction are the session's.

        Args:
            cable: The session's cable.
            clip: The session's clip.
            **changes: Other :class:`ClipRunConfig` fields (e.g. ``frame_rate_hz``).
        """
        base = ClipTestConfig()
        piece = cable.replace(
            length_m=base.setup.cable.length_m, n_segments=base.setup.cable.n_segments
        )
        setup = dataclasses.replace(base.setup, cable=piece, clip=clip)
        return cls(experiment=dataclasses.replace(base, setup=setup), **changes)


def clip_fixing_producer(config: ClipRunConfig | None = None) -> FrameProducer:
    """The producer of one simulated clip-fixing run (see the module docstring)."""
    config = config or ClipRunConfig()

    def produce(control: RunControl) -> None:
        control.publish_phase("building the cell; both arms grasp the cable")
        _ClipRun(config, control).run()

    return produce


class _ClipRun:
    """One run where it is produced: the cell, the skill, and the plant that streams frames."""

    def __init__(self, config: ClipRunConfig, control: RunControl) -> None:
        experiment = config.experiment
        self._setup = prepare_clip_setup(experiment.setup)
        self._cell = self._setup.cell
        self._config = config
        self._control = control
        self._strategy = experiment.strategy(config.strategy)
        self._runner: SkillRunner = self._strategy.start(self._setup.task, experiment.skill)
        self._plant = CellPlant(self._cell, self._setup.task, experiment.plant)
        dt = self._cell.config.control_dt_s
        self._every = max(1, round(1.0 / (config.frame_rate_hz * dt)))
        self._max_ticks = round(1.5 * experiment.skill.t_max_s / dt) + 10
        self._ticks = 0
        self._node = self._runner.node
        self._reading: Measurement | None = None
        self._emitted_at: float | None = None
        self._wall_period_s = 1.0 / config.min_frames_per_s
        self._next_wall_s = 0.0
        self._camera = CameraFeed(self._cell.model)
        control.publish_layout(self._cell.scene.layout)

    def run(self) -> None:
        """Every primitive of the skill, then the hold; frees the camera on the way out."""
        try:
            self._emit()
            while not self._runner.done:
                self._runner.step_primitive(self, self._max_ticks)
                self._control.primitive_done()
            settle = round(self._config.experiment.settle_s / self._cell.config.control_dt_s)
            for _ in range(settle):
                self.apply(self._runner.commands)
            self._emit()
            state = self._plant.state
            clips = ", ".join(f"{c.name} {c.state}" for c in state.clips)
            self._control.publish_summary(
                f"the skill ended in {self._runner.node} after "
                f"{self._runner.transitions[-1].t_s:.2f} s; {clips}"
            )
        finally:
            self._camera.close()

    # --- the runner's Plant ----------------------------------------------------------------

    def measure(self) -> Measurement:
        """The cell plant's reading, remembered: the status reports the force the skill read."""
        self._reading = self._plant.measure()
        return self._reading

    def apply(self, commands: ArmCommands) -> None:
        """One cell tick; a frame every few ticks and whenever the node changed."""
        if self._runner.node == self._strategy.position_controlled_from:
            self._plant.position_control = True  # and so it stays to the end (the baseline)
        self._plant.apply(commands)
        self._ticks += 1
        if (
            self._runner.node != self._node
            or self._ticks % self._every == 0
            or time.perf_counter() >= self._next_wall_s
        ):
            self._emit()

    # --- frames ----------------------------------------------------------------------------

    def _emit(self) -> None:
        state = self._plant.state
        if self._emitted_at is not None and state.time_s <= self._emitted_at:
            return  # this tick's frame is out already
        self._emitted_at = state.time_s
        self._next_wall_s = time.perf_counter() + self._wall_period_s
        self._node = self._runner.node
        self._control.emit(Frame.from_cell_state(state, self._node), self._status(state))
        self._camera.serve(self._control, self._cell.data)

    def _status(self, state: CellState) -> StatusSample:
        force = np.zeros(3) if self._reading is None else self._reading.f_leader_ext_N
        status = self._runner.status
        seated = tuple(c.state == "seated" for c in state.clips)
        pending = [c.name for c in state.clips if c.state != "seated"]
        return StatusSample(
            t=state.time_s,
            f_u=opening_force_N(self._setup.task, force),
            f_norm=float(np.linalg.norm(force)),
            tensity=bool(status is not None and status.tensity),
            contact=bool(status is not None and status.contact),
            active=pending[0] if pending else "",
            seated=seated,
        )
