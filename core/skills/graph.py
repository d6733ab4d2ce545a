"""The skill as data: manipulation primitives as nodes, triggers as directed edges."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property

from core import validate
from core.errors import SkillError
from core.skills.primitive import ManipulationPrimitive
from core.skills.triggers import Trigger


@dataclass(frozen=True)
class Edge:
    """A transition from node ``source`` to node ``target``.

    The edge fires at the tick its trigger has held, on consecutive ticks of the source node,
    for ``hold_s`` of measured time (each holding tick counts the period since the tick before;
    0: the first tick it holds). A debounce in seconds means the same at any control rate.
    With ``mark`` set, the leader position at the first of those ticks is remembered under that
    name (e.g. the contact point ``x_c``).

    Attributes:
        source: Name of the node the edge leaves.
        target: Name of the node the edge enters.
        trigger: The condition.
        hold_s: Debounce, how long the trigger must hold, in [s] (>= 0).
        mark: Name under which to remember the leader position, or None.
    """

    source: str
    target: str
    trigger: Trigger
    hold_s: float = 0.0
    mark: str | None = None

    def __post_init__(self) -> None:
        validate.non_negative("hold_s", self.hold_s)
        if not isinstance(self.trigger, Trigger):
            raise SkillError(f"edge {self.source} -> {self.target}: trigger must be a Trigger")

    @property
    def description(self) -> str:
        """``source -> target [condition]``, with the debounce if any."""
        debounce = f" for {self.hold_s * 1e3:g} ms" if self.hold_s > 0.0 else ""
        return f"{self.source} -> {self.target} [{self.trigger.description}{debounce}]"


@dataclass(frozen=True)
class SkillGraph:
    """A directed transition graph of manipulation primitives.

    Edges leaving a node are tried in the order given; the first that fires wins, so safety
    edges (see :func:`guard_edges`) go first. At most one transition happens per tick.

    Attributes:
        name: The skill's name (e.g. ``contact_aware``).
        nodes: The primitives, with unique names.
        edges: The transitions, in priority order.
        initial: Name of the start node.
    """

    name: str
    nodes: tuple[ManipulationPrimitive, ...]
    edges: tuple[Edge, ...]
    initial: str

    def __post_init__(self) -> None:
        nodes = tuple(self.nodes)
        edges = tuple(self.edges)
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "edges", edges)
        names = [n.name for n in nodes]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise SkillError(
                f"skill {self.name!r}: node names must be unique, repeated {duplicates}"
            )
        if self.initial not in names:
            raise SkillError(f"skill {self.name!r}: initial node {self.initial!r} not in {names}")
        for edge in edges:
            for end in (edge.source, edge.target):
                if end not in names:
                    raise SkillError(
                        f"skill {self.name!r}: edge {edge.description} names an unknown node "
                        f"{end!r}; nodes are {names}"
                    )
        for node in nodes:
            leaving = [e for e in edges if e.source == node.name]
            if node.terminal and leaving:
                raise SkillError(f"skill {self.name!r}: terminal node {node.name!r} has edges")
            if not node.terminal and not leaving:
                raise SkillError(f"skill {self.name!r}: node {node.name!r} has no way out")
        if not any(n.terminal for n in nodes):
            raise SkillError(f"skill {self.name!r} has no terminal node")

    def node(self, name: str) -> ManipulationPrimitive:
        """The node called ``name``."""
        for node in self.nodes:
            if node.name == name:
                return node
        raise SkillError(f"skill {self.name!r} has no node {name!r}")

    def outgoing(self, name: str) -> tuple[Edge, ...]:
        """The edges leaving ``name``, in priority order."""
        return self._outgoing.get(name, ())

    @cached_property
    def _outgoing(self) -> dict[str, tuple[Edge, ...]]:
        return {n.name: tuple(e for e in self.edges if e.source == n.name) for n in self.nodes}

    def describe(self) -> tuple[str, ...]:
        """One line per edge, in order, for logs and the workbench."""
        return tuple(e.description for e in self.edges)


def guard_edges(
    nodes: Iterable[ManipulationPrimitive], target: str, triggers: Iterable[Trigger]
) -> tuple[Edge, ...]:
    """Edges from every non-terminal node to ``target``, one per trigger, firing at once."""
    triggers = tuple(triggers)
    return tuple(
        Edge(node.name, target, trigger)
        for node in nodes
        if not node.terminal
        for trigger in triggers
    )
