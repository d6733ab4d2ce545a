"""The paper's clip-fixing experiment: the contact-aware skill against pure motion control.

Both strategies (:mod:`core.experiments.strategies`: the contact-aware skill with its seat
check, the position-controlled baseline) run on forks of one prepared cell
(:mod:`core.experiments.clip_setup`), so they start from the same state. Each run records, per
control tick, the force f_u the skill read on the leader (the estimate, plus any sensor noise),
the true contact force on the leader's hand along u, the skill's node, the cable's depth in the
real clip, the force the clip's back wall presses on the cable and the cable's stretch; after
the skill ends, the arms hold for ``settle_s`` before the cable's final depth and seat are
judged.

Definitions: ``success`` is the skill ending in its successful terminal node with the cable
seated; ``depth`` is how far the cable's centre line, where it crosses the clip's middle plane,
has passed the clip's entry along -u; ``contact_stages`` counts rises of f_u above F_c with
the skill's own hysteresis and debounce; ``peak_force`` is the largest f_u the skill read;
``back_wall_contact`` is any tick with the back wall pushing the cable with more than
``back_wall_force_N``; ``stretch`` is the cable's length over its rest length, minus 1.

The experiment's skill parameters differ from :class:`ClipFixingParams`' defaults in the
stretching force only (f_s = 10 N, F_s = 5 N): the leader pushes the cable through a free span of
about 2 cm, whose transverse stiffness comes mostly from its tension, and with 4 N the span
bends so much before the lips give that the released cable springs deep into the seat.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core import validate
from core.atomic import write_atomic
from core.errors import ParameterError, SkillError
from core.experiments.clip_setup import ClipSetup, ClipSetupParams, prepare_clip_setup
from core.experiments.strategies import STRATEGIES, Strategy, make_strategy
from core.sim.cell import Cell
from core.sim.clip import ClipHandle
from core.sim.contact import contact_force_on_flex
from core.skills import ClipFixingParams, SkillRunner, contact_stages
from core.skills.cell_plant import CellPlant, CellPlantConfig
from core.skills.interface import ArmCommands


def experiment_skill_params() -> ClipFixingParams:
    """The skill parameters of the experiment (see the module docstring)."""
    return ClipFixingParams(F_s_N=5.0, f_s_N=10.0)


@dataclass(frozen=True)
class ClipTestConfig:
    """Everything one clip test depends on.

    Attributes:
        setup: The cell, cable, clip and grasp.
        skill: Parameters of both strategies (the same stretching, speeds and limits).
        plant: The adapter's stiffness shaping and force noise.
        settle_s: Hold after the skill ends before the cable is judged, in [s].
        back_wall_force_N: Back-wall force on the cable that counts as contact, in [N].
        seat_margin_m: The contact-aware skill's least travel past x_c before it may succeed,
            in [m] (see :mod:`core.experiments.strategies`); None: the nominal clip's lip
            passage, lip radius plus cable radius (3.5 mm for the 2 cm clip); 0: the paper's
            plain test.
        seat_check_s: How long the contact-aware skill's exit condition must hold while it
            still pushes, in [s] (30 ms, three times the skill's debounce; see
            :mod:`core.experiments.strategies`).
    """

    setup: ClipSetupParams = field(default_factory=ClipSetupParams)
    skill: ClipFixingParams = field(default_factory=experiment_skill_params)
    plant: CellPlantConfig = field(default_factory=CellPlantConfig)
    settle_s: float = 0.1
    back_wall_force_N: float = 0.1
    seat_margin_m: float | None = None
    seat_check_s: float = 0.030

    def __post_init__(self) -> None:
        validate.non_negative("settle_s", self.settle_s)
        validate.positive("back_wall_force_N", self.back_wall_force_N)
        if self.seat_margin_m is not None:
            validate.non_negative("seat_margin_m", self.seat_margin_m)
        validate.non_negative("seat_check_s", self.seat_check_s)

    @property
    def skill_seat_margin_m(self) -> float:
        """The seating margin the contact-aware skill uses, in [m]."""
        if self.seat_margin_m is not None:
            return self.seat_margin_m
        return self.setup.clip.snug_depth_m

    def strategy(self, name: str) -> Strategy:
        """The strategy ``name`` with this configuration's skill parameters and seat check."""
        skill = self.skill.replace(
            seat_margin_m=self.skill_seat_margin_m, seat_check_s=self.seat_check_s
        )
        return make_strategy(name, skill)


@dataclass(frozen=True)
class RunTrace:
    """Per-tick records of one run (K ticks), skill time.

    Attributes:
        t_s: Skill time, in [s].  # (K,)
        f_u_N: Force on the opening u the skill read on the leader, in [N].  # (K,)
        f_true_u_N: True contact force on the leader's hand along u, in [N].  # (K,)
        node: The skill's node after each tick.  # (K,)
        depth_m: The cable's depth in the real clip, in [m] (NaN while it misses the clip's
            middle plane).  # (K,)
        wall_force_N: Magnitude of the back wall's force on the cable, in [N].  # (K,)
        tension_N: Cable tension the leader read, in [N].  # (K,)
    """

    t_s: tuple[float, ...]
    f_u_N: tuple[float, ...]
    f_true_u_N: tuple[float, ...]
    node: tuple[str, ...]
    depth_m: tuple[float, ...]
    wall_force_N: tuple[float, ...]
    tension_N: tuple[float, ...]

    def to_dict(self) -> dict:
        """The issue's ``trace`` object: t, f_u, f_true_u, node."""
        return {
            "t": list(self.t_s),
            "f_u": list(self.f_u_N),
            "f_true_u": list(self.f_true_u_N),
            "node": list(self.node),
        }


@dataclass(frozen=True)
class StrategyRun:
    """The outcome of one strategy (see the module docstring for the definitions).

    Attributes:
        strategy: ``contact_aware`` or ``motion_only``.
        success: The skill succeeded and the cable is seated.
        seated: The clip holds the cable at the end.
        contact_stages: Rises of f_u above F_c.
        peak_force_N: Largest f_u read, in [N].
        final_depth_m: The cable's depth at the end, in [m].
        seat_depth_m: Depth of a snugly seated cable (just behind the lips), in [m].
        back_wall_contact: The cable touched the back wall.
        duration_s: Skill time until its terminal node, in [s].
        estimator_rms_N: RMS of the leader's force estimate minus the true contact force (3-D
            error norm, without the added sensor noise), in [N].
        peak_tension_N: Largest cable tension the leader read, in [N].
        peak_wall_force_N: Largest force the back wall pressed on the cable, in [N].
        final_wall_force_N: That force at the end (after the settling hold), in [N].
        peak_stretch: Largest stretch of the cable (length over rest length, minus 1).
        final_node: The terminal node.
        wall_s: Wall time of the run, in [s].
        trace: The per-tick records.
    """

    strategy: str
    success: bool
    seated: bool
    contact_stages: int
    peak_force_N: float
    final_depth_m: float
    seat_depth_m: float
    back_wall_contact: bool
    duration_s: float
    estimator_rms_N: float
    peak_tension_N: float
    peak_wall_force_N: float
    final_wall_force_N: float
    peak_stretch: float
    final_node: str
    wall_s: float
    trace: RunTrace

    def to_dict(self) -> dict:
        """The issue's run object (exactly its keys)."""
        return {
            "strategy": self.strategy,
            "success": self.success,
            "seated": self.seated,
            "contact_stages": self.contact_stages,
            "peak_force": self.peak_force_N,
            "final_depth": self.final_depth_m,
            "seat_depth": self.seat_depth_m,
            "back_wall_contact": self.back_wall_contact,
            "duration": self.duration_s,
            "trace": self.trace.to_dict(),
        }


@dataclass(frozen=True)
class ClipTestResult:
    """Both strategies' runs, in :data:`STRATEGIES` order."""

    runs: tuple[StrategyRun, ...]

    def run(self, strategy: str) -> StrategyRun:
        """The run of ``strategy``."""
        for run in self.runs:
            if run.strategy == strategy:
                return run
        ran = [r.strategy for r in self.runs]
        raise ParameterError(f"no run of strategy {strategy!r}; ran {ran}")

    def to_dict(self) -> dict:
        """``{"runs": [...]}`` as the issue specifies."""
        return {"runs": [run.to_dict() for run in self.runs]}

    def write_json(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dict` as JSON, atomically; returns the path."""
        return write_atomic(path, json.dumps(self.to_dict()) + "\n")


def cable_depth_m(clip: ClipHandle, vertices: np.ndarray) -> float:
    """Depth of the cable's centre line past the clip's entry along -u, in [m].

    Taken where the centre line crosses the clip's middle plane (clip y = 0); NaN if it does
    not cross it.
    """
    local = clip.to_clip(vertices)
    y = local[:, 1]
    crossing = np.flatnonzero((y[:-1] <= 0.0) != (y[1:] <= 0.0))
    if crossing.size == 0:
        return float("nan")
    i = int(crossing[0])
    w = y[i] / (y[i] - y[i + 1])
    return float(-(local[i, 0] + w * (local[i + 1, 0] - local[i, 0])))


class _RecordingPlant(CellPlant):
    """The cell plant, recording per tick what the experiment judges."""

    def __init__(self, setup: ClipSetup, cell: Cell, config: ClipTestConfig) -> None:
        super().__init__(cell, setup.task, config.plant)
        self._clip = setup.clip
        self._u = setup.task.opening_world
        model = cell.model
        self._flex = cell.scene.cable.flex_id(model)
        self._back_wall = np.array([model.geom(f"{setup.clip.name}/back_wall").id])
        self._rest_length_m = setup.params.cable.length_m
        self.f_true_u_N: list[float] = []
        self.f_error_N: list[float] = []
        self.depth_m: list[float] = []
        self.wall_force_N: list[float] = []
        self.stretch: list[float] = []

    def apply(self, commands: ArmCommands) -> None:
        super().apply(commands)
        state = self.state
        leader = state.leader
        self.f_true_u_N.append(float(leader.wrench_true[:3] @ self._u))
        self.f_error_N.append(float(np.linalg.norm(leader.wrench_estimate[:3]
                                                   - leader.wrench_true[:3])))
        vertices = state.cable_vertices
        self.depth_m.append(cable_depth_m(self._clip, vertices))
        force = contact_force_on_flex(self.cell.model, self.cell.data, self._flex,
                                      self._back_wall)
        self.wall_force_N.append(float(np.linalg.norm(force)))
        length = float(np.linalg.norm(np.diff(vertices, axis=0), axis=1).sum())
        self.stretch.append(length / self._rest_length_m - 1.0)


def drive(runner: SkillRunner, plant: CellPlant, strategy: Strategy, max_ticks: int) -> None:
    """Tick ``runner`` on ``plant`` to its terminal node, position control as ``strategy`` says.

    Raises:
        SkillError: The skill did not end within ``max_ticks``.
    """
    validate.at_least("max_ticks", max_ticks, 1)
    for _ in range(max_ticks):
        commands = runner.step(plant.measure())
        if runner.node == strategy.position_controlled_from:
            plant.position_control = True  # and so it stays to the end
        plant.apply(commands)
        if runner.done:
            return
    raise SkillError(f"skill {runner.graph.name!r} did not end within {max_ticks} ticks")


def run_strategy(setup: ClipSetup, strategy: str, config: ClipTestConfig) -> StrategyRun:
    """Run ``strategy`` on a fork of ``setup``'s cell and judge the outcome."""
    wall = time.perf_counter()
    plan = config.strategy(strategy)
    runner = plan.start(setup.task, config.skill)
    cell = setup.fork()
    plant = _RecordingPlant(setup, cell, config)
    dt = cell.config.control_dt_s
    # The graph's t_max edge ends every run; the tick budget only guards against a bad graph.
    drive(runner, plant, plan, max_ticks=round(1.5 * config.skill.t_max_s / dt) + 10)
    ticks = len(plant.depth_m)
    for _ in range(round(config.settle_s / dt)):
        plant.apply(runner.commands)  # the terminal node's hold
    state = plant.state
    trace = runner.trace
    p = config.skill
    clip = setup.clip
    seated = clip.state(cell.model, cell.data, state.cable_vertices) == "seated"
    errors = np.asarray(plant.f_error_N[:ticks])
    wall_force = np.asarray(plant.wall_force_N)
    return StrategyRun(
        strategy=strategy,
        success=bool(runner.succeeded and seated),
        seated=bool(seated),
        contact_stages=contact_stages(
            trace.f_u_N, p.F_c_N, p.hysteresis_N, max(1, round(p.debounce_s / dt))
        ),
        peak_force_N=float(np.max(trace.f_u_N)),
        final_depth_m=cable_depth_m(clip, state.cable_vertices),
        seat_depth_m=float((clip.entry_world - clip.seat_world) @ clip.opening_world),
        back_wall_contact=bool(np.any(wall_force > config.back_wall_force_N)),
        duration_s=float(trace.t_s[-1]),
        estimator_rms_N=float(np.sqrt(np.mean(errors**2))),
        peak_tension_N=float(np.max(trace.tension_N)),
        peak_wall_force_N=float(wall_force.max()),
        final_wall_force_N=float(wall_force[-1]),
        peak_stretch=float(max(plant.stretch)),
        final_node=runner.node,
        wall_s=time.perf_counter() - wall,
        trace=RunTrace(
            t_s=tuple(trace.t_s.tolist()),
            f_u_N=tuple(trace.f_u_N.tolist()),
            f_true_u_N=tuple(plant.f_true_u_N[:ticks]),
            node=tuple(trace.node.tolist()),
            depth_m=tuple(plant.depth_m[:ticks]),
            wall_force_N=tuple(plant.wall_force_N[:ticks]),
            tension_N=tuple(trace.tension_N.tolist()),
        ),
    )


def run_clip_test(
    config: ClipTestConfig | None = None, strategies: tuple[str, ...] = STRATEGIES
) -> ClipTestResult:
    """Prepare the cell once and run each strategy from that same start."""
    config = config or ClipTestConfig()
    setup = prepare_clip_setup(config.setup)
    return ClipTestResult(tuple(run_strategy(setup, s, config) for s in strategies))
