"""What a running skill records: its transitions, per-tick traces, and contact-stage counting."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType

import numpy as np

from core import validate
from core.validate import frozen_array


@dataclass(frozen=True)
class Transition:
    """One fired edge.

    Attributes:
        t_s: Skill time of the tick the edge fired, in [s].
        source: Node left.
        target: Node entered.
        trigger: The trigger's description.
        values: The values the trigger read at that tick (unit in the key).
    """

    t_s: float
    source: str
    target: str
    trigger: str
    values: Mapping[str, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", MappingProxyType(dict(self.values)))

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "t": self.t_s,
            "from": self.source,
            "to": self.target,
            "trigger": self.trigger,
            "values": dict(self.values),
        }


@dataclass(frozen=True)
class SkillTrace:
    """Per-tick arrays of a skill run (K ticks); ``node`` is the node commanding after that tick.

    Attributes:
        t_s: Skill time, in [s].  # (K,)
        f_ext_N: External force on the leader, world, in [N].  # (K, 3)
        f_u_N: Its projection on the opening u, in [N].  # (K,)
        tension_N: Tension read by the leader, in [N].  # (K,)
        depth_m: Leader position along -u relative to the clip entry, in [m].  # (K,)
        tensity: T.  # (K,)
        contact: C.  # (K,)
        node: Node name.  # (K,)
    """

    t_s: np.ndarray
    f_ext_N: np.ndarray
    f_u_N: np.ndarray
    tension_N: np.ndarray
    depth_m: np.ndarray
    tensity: np.ndarray
    contact: np.ndarray
    node: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "t_s", frozen_array(self.t_s, float))
        object.__setattr__(self, "f_ext_N", frozen_array(self.f_ext_N, float).reshape(-1, 3))
        for name in ("f_u_N", "tension_N", "depth_m"):
            object.__setattr__(self, name, frozen_array(getattr(self, name), float))
        object.__setattr__(self, "tensity", frozen_array(self.tensity, bool))
        object.__setattr__(self, "contact", frozen_array(self.contact, bool))
        object.__setattr__(self, "node", frozen_array(self.node, str))

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def to_dict(self) -> dict:
        """JSON-ready lists, keyed by field name without unit suffix (t, f_ext, f_u, ...)."""
        out = {}
        for field in fields(self):
            key = field.name.removesuffix("_s").removesuffix("_N").removesuffix("_m")
            out[key] = getattr(self, field.name).tolist()
        return out


def contact_stages(
    f_u_N: np.ndarray, threshold_N: float = 5.0, hysteresis_N: float = 0.0, min_ticks: int = 1
) -> int:
    """Count contact stages of ``f_u_N`` as the skill's status and edges see them.

    The contact flag follows the status estimator (:class:`core.skills.status.
    DloStatusEstimator`): it sets on the first sample above ``threshold_N`` and clears on the
    first below ``threshold_N - hysteresis_N``. A stage begins when the flag has stayed set
    for ``min_ticks`` consecutive samples, as an edge on C = 1 with the skill's debounce fires,
    and the next can only begin after the flag has stayed clear as long. So a trace counts the
    contact the skill itself latched: with the skill's band and debounce, a force that crosses
    F_c and stays above the release level long enough is one stage even when it dips back
    under F_c within the debounce. Defaults count plain crossings of a clean signal.

    Args:
        f_u_N: Force on the opening over time, in [N].  # (K,)
        threshold_N: The contact threshold F_c, in [N].
        hysteresis_N: Release band below the threshold, in [N].
        min_ticks: Consecutive samples the flag must hold to begin or end a stage (>= 1).
    """
    validate.non_negative("hysteresis_N", hysteresis_N)
    validate.at_least("min_ticks", min_ticks, 1)
    release_N = threshold_N - hysteresis_N
    stages = 0
    flag = touching = False
    run = 0
    for value in np.asarray(f_u_N, dtype=float).reshape(-1):
        flag = value > (release_N if flag else threshold_N)
        run = run + 1 if flag != touching else 0
        if run >= min_ticks:
            touching = flag
            run = 0
            stages += int(touching)
    return stages
