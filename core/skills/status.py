"""The DLO status (S_t, x_h, T, C) and its estimation from the leader's external force.

Sign convention: ``f_ext`` is the force the environment exerts on the robot. The leader pulls
the cable along +x' (away from the follower), so a taut cable pulls the leader back along -x' and
the tension read by the leader is ``-f_ext . x'``. When the cable is pushed into the clip along -u
the clip pushes back along +u, so ``f_u = f_ext . u`` is positive during contact. Contact is
the signed test f_u > F_c (the paper's "magnitude of the projection in the moving direction"): a
force pulling the cable into the clip is not a contact with its entry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core import validate
from core.errors import ParameterError
from core.skills._vectors import points3, vec3
from core.skills.task import ClipTask


@dataclass(frozen=True)
class DloStatus:
    """The paper's DLO status 4-tuple.

    Attributes:
        shape: The cable's vertices S_t in world, in [m], or None until perceived.  # (N, 3)
        head: The grasped head x_h in world (leader grasp point), in [m].  # (3,)
        tensity: T, the cable is taut (the along-cable force is above F_s).
        contact: C, the cable touches the clip (f_u above F_c), only ever set while T = 1.
    """

    shape: np.ndarray | None
    head: np.ndarray
    tensity: bool
    contact: bool

    def __post_init__(self) -> None:
        if self.shape is not None:
            object.__setattr__(self, "shape", points3("shape", self.shape))
        object.__setattr__(self, "head", vec3("head", self.head))
        if self.contact and not self.tensity:
            raise ParameterError(
                "DloStatus: contact is only trusted while taut (C = 1 needs T = 1)"
            )


@dataclass(frozen=True)
class StatusThresholds:
    """Thresholds of the T and C estimates.

    T switches to 1 when the tension exceeds ``F_s_N`` and back to 0 when it falls below
    ``F_s_N - hysteresis_N``; the raw contact flag likewise with ``F_c_N``. With zero hysteresis
    both are plain strict comparisons, as in the paper.

    Attributes:
        F_s_N: Tension threshold F_s, in [N].
        F_c_N: Contact threshold F_c on f_u, in [N].
        hysteresis_N: Width of the release band below each threshold, in [N].
    """

    F_s_N: float
    F_c_N: float
    hysteresis_N: float = 0.0

    def __post_init__(self) -> None:
        validate.positive("F_s_N", self.F_s_N)
        validate.positive("F_c_N", self.F_c_N)
        validate.non_negative("hysteresis_N", self.hysteresis_N)
        if self.hysteresis_N >= min(self.F_s_N, self.F_c_N):
            raise ParameterError(
                f"hysteresis_N must be below both F_s_N and F_c_N, got {self.hysteresis_N:g} N "
                f"with F_s_N = {self.F_s_N:g} N, F_c_N = {self.F_c_N:g} N"
            )


def tension_N(task: ClipTask, f_ext_N: np.ndarray) -> float:
    """Cable tension read by the leader, -f_ext . x', in [N] (positive when taut)."""
    return float(-(np.asarray(f_ext_N, dtype=float) @ task.tangent_world))


def opening_force_N(task: ClipTask, f_ext_N: np.ndarray) -> float:
    """Projection f_u = f_ext . u of the external force on the opening, in [N] (> 0 in contact)."""
    return float(np.asarray(f_ext_N, dtype=float) @ task.opening_world)


class DloStatusEstimator:
    """Computes T and C tick by tick from the leader's estimated external force.

    Stateful only through the hysteresis: each flag remembers whether it was set at the last tick.
    """

    def __init__(self, task: ClipTask, thresholds: StatusThresholds) -> None:
        self._task = task
        self._thresholds = thresholds
        self._taut = False
        self._touching = False

    @property
    def thresholds(self) -> StatusThresholds:
        """The thresholds in use."""
        return self._thresholds

    def reset(self) -> None:
        """Forget the previous flags (T = C = 0)."""
        self._taut = False
        self._touching = False

    def update(
        self, head_world: np.ndarray, f_ext_N: np.ndarray, shape_world: np.ndarray | None = None
    ) -> DloStatus:
        """Return the status for this tick's leader position and external force.

        Args:
            head_world: Leader grasp point x_h in world, in [m].  # (3,)
            f_ext_N: Force the environment exerts on the leader, in [N].  # (3,)
            shape_world: The cable's vertices S_t in world, in [m], if known.  # (N, 3)
        """
        f = vec3("f_ext_N", f_ext_N)
        th = self._thresholds
        band = th.hysteresis_N
        tension = tension_N(self._task, f)
        f_u = opening_force_N(self._task, f)
        self._taut = tension > (th.F_s_N - band if self._taut else th.F_s_N)
        self._touching = f_u > (th.F_c_N - band if self._touching else th.F_c_N)
        return DloStatus(
            shape=shape_world,
            head=head_world,
            tensity=self._taut,
            contact=self._taut and self._touching,
        )
