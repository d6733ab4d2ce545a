"""Stepping a skill graph: tick by tick, primitive by primitive, or to the end."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Protocol

import numpy as np

from core import validate
from core.errors import SkillError
from core.skills.context import TickContext
from core.skills.graph import Edge, SkillGraph
from core.skills.interface import ArmCommands, Measurement
from core.skills.primitive import ManipulationPrimitive
from core.skills.status import (
    DloStatus,
    DloStatusEstimator,
    StatusThresholds,
    opening_force_N,
    tension_N,
)
from core.skills.task import ClipTask
from core.skills.trace import SkillTrace, Transition

DEFAULT_MAX_TICKS = 1_000_000
# Float slack in comparing a debounce's summed tick periods with its length (10 x 1 ms sums
# to 9.999...e-3 s).
HOLD_TOLERANCE_S = 1e-9


class Plant(Protocol):
    """What the runner drives in closed loop (the simulated cell behind an adapter, or a model)."""

    def measure(self) -> Measurement:
        """The reading at the current tick."""

    def apply(self, commands: ArmCommands) -> None:
        """Apply ``commands`` for one control period and advance to the next tick."""


class SkillRunner:
    """Executes a :class:`SkillGraph` on a clip task, one measurement per tick.

    Per tick: the commanded travel of the previous period is integrated, the DLO status is
    estimated, the current node's edges are tried in order (at most one fires; its debounce counts
    consecutive ticks), and the node active after that commands both arms. Everything is recorded:
    :attr:`transitions` and :attr:`trace`.
    """

    def __init__(self, graph: SkillGraph, task: ClipTask, thresholds: StatusThresholds) -> None:
        self._graph = graph
        self._task = task
        self._estimator = DloStatusEstimator(task, thresholds)
        self._node = graph.node(graph.initial)
        self._t0_s: float | None = None
        self._t_prev_s = 0.0
        self._t_node_s = 0.0
        self._travel_m = 0.0
        self._velocity_world = np.zeros(3)
        self._depth_m: float | None = None
        self._depth_rate_m_s = 0.0
        self._held: dict[int, tuple[float, np.ndarray]] = {}
        self._marks: dict[str, np.ndarray] = {}
        self._transitions: list[Transition] = []
        self._status: DloStatus | None = None
        self._commands: ArmCommands | None = None
        self._rows: dict[str, list] = {
            k: [] for k in ("t", "f", "f_u", "tension", "depth", "T", "C", "node")
        }

    @property
    def graph(self) -> SkillGraph:
        """The skill being run."""
        return self._graph

    @property
    def task(self) -> ClipTask:
        """The clip task."""
        return self._task

    @property
    def node(self) -> str:
        """Name of the current node."""
        return self._node.name

    @property
    def primitive(self) -> ManipulationPrimitive:
        """The current node."""
        return self._node

    @property
    def done(self) -> bool:
        """Whether a terminal node was reached."""
        return self._node.terminal

    @property
    def succeeded(self) -> bool:
        """Whether the skill ended in a successful terminal node."""
        return self._node.terminal and self._node.succeeded

    @property
    def status(self) -> DloStatus | None:
        """The DLO status of the last tick (None before the first)."""
        return self._status

    @property
    def commands(self) -> ArmCommands | None:
        """The commands of the last tick (None before the first)."""
        return self._commands

    @property
    def marks(self) -> Mapping[str, np.ndarray]:
        """Remembered positions (e.g. the contact point ``x_c``), world, in [m]."""
        return MappingProxyType(self._marks)

    @property
    def transitions(self) -> tuple[Transition, ...]:
        """The transition log, oldest first."""
        return tuple(self._transitions)

    @property
    def trace(self) -> SkillTrace:
        """Per-tick arrays recorded so far."""
        rows = self._rows
        return SkillTrace(
            t_s=rows["t"],
            f_ext_N=np.array(rows["f"], dtype=float).reshape(-1, 3),
            f_u_N=rows["f_u"],
            tension_N=rows["tension"],
            depth_m=rows["depth"],
            tensity=rows["T"],
            contact=rows["C"],
            node=rows["node"],
        )

    def step(self, measurement: Measurement) -> ArmCommands:
        """Process one tick and return both arms' commands for the next control period."""
        if self.done:
            raise SkillError(f"skill {self._graph.name!r} already ended in {self.node!r}")
        if self._t0_s is None:
            self._t0_s = measurement.t_s
            dt_s = 0.0
        else:
            dt_s = measurement.t_s - self._t_prev_s
            if dt_s <= 0.0:
                raise SkillError(
                    f"measurement time must increase, got {measurement.t_s:g} s after "
                    f"{self._t_prev_s:g} s"
                )
        self._t_prev_s = measurement.t_s
        self._travel_m += float(self._velocity_world @ -self._task.opening_world) * dt_s
        depth_m = self._task.depth(measurement.x_leader_world)
        if self._depth_m is not None and dt_s > 0.0:
            self._depth_rate_m_s = (depth_m - self._depth_m) / dt_s
        self._depth_m = depth_m
        self._status = self._estimator.update(
            measurement.x_leader_world, measurement.f_leader_ext_N, measurement.shape_world
        )
        ctx = self._context(measurement, dt_s)
        if self._try_edges(ctx):
            ctx = self._context(measurement, dt_s)
        self._commands = self._node.commands(ctx, self._task)
        self._velocity_world = self._commands.leader.velocity_world
        self._record(ctx)
        return self._commands

    def step_primitive(self, plant: Plant, max_ticks: int = DEFAULT_MAX_TICKS) -> Transition:
        """Tick ``plant`` until the current node is left; return that transition."""
        validate.at_least("max_ticks", max_ticks, 1)
        count = len(self._transitions)
        for _ in range(max_ticks):
            plant.apply(self.step(plant.measure()))
            if len(self._transitions) > count:
                return self._transitions[-1]
        raise SkillError(f"node {self.node!r} not left within {max_ticks} ticks")

    def run(self, plant: Plant, max_ticks: int = DEFAULT_MAX_TICKS) -> bool:
        """Tick ``plant`` until a terminal node; return whether the skill succeeded."""
        validate.at_least("max_ticks", max_ticks, 1)
        for _ in range(max_ticks):
            plant.apply(self.step(plant.measure()))
            if self.done:
                return self.succeeded
        raise SkillError(f"skill {self._graph.name!r} did not end within {max_ticks} ticks")

    def _context(self, measurement: Measurement, dt_s: float) -> TickContext:
        t_s = measurement.t_s - self._t0_s
        f_ext = measurement.f_leader_ext_N
        return TickContext(
            t_s=t_s,
            t_node_s=t_s - self._t_node_s,
            dt_s=dt_s,
            x_leader_world=measurement.x_leader_world,
            f_ext_N=f_ext,
            tension_N=tension_N(self._task, f_ext),
            f_u_N=opening_force_N(self._task, f_ext),
            depth_m=self._depth_m,
            travel_m=self._travel_m,
            depth_rate_m_s=self._depth_rate_m_s,
            status=self._status,
            marks=MappingProxyType(dict(self._marks)),
            task=self._task,
        )

    def _try_edges(self, ctx: TickContext) -> bool:
        """Advance the debounce timers; fire the first ripe edge. True if one fired."""
        for index, edge in enumerate(self._graph.outgoing(self.node)):
            if not edge.trigger.holds(ctx):
                self._held.pop(index, None)
                continue
            held_s, first_x = self._held.get(index, (0.0, ctx.x_leader_world))
            held_s += ctx.dt_s
            self._held[index] = (held_s, first_x)
            if held_s >= edge.hold_s - HOLD_TOLERANCE_S:
                self._fire(edge, ctx, first_x)
                return True
        return False

    def _fire(self, edge: Edge, ctx: TickContext, first_x_world: np.ndarray) -> None:
        self._transitions.append(
            Transition(
                ctx.t_s,
                edge.source,
                edge.target,
                edge.trigger.description,
                edge.trigger.values(ctx),
            )
        )
        if edge.mark is not None:
            self._marks[edge.mark] = first_x_world
        self._node = self._graph.node(edge.target)
        self._t_node_s = ctx.t_s
        self._travel_m = 0.0
        self._held.clear()

    def _record(self, ctx: TickContext) -> None:
        rows = self._rows
        rows["t"].append(ctx.t_s)
        rows["f"].append(ctx.f_ext_N)
        rows["f_u"].append(ctx.f_u_N)
        rows["tension"].append(ctx.tension_N)
        rows["depth"].append(ctx.depth_m)
        rows["T"].append(ctx.status.tensity)
        rows["C"].append(ctx.status.contact)
        rows["node"].append(self.node)
