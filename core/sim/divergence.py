"""The per-tick test of the cell's state for NaN and runaway speeds, compiled.

:meth:`core.sim.cell.Cell._check_divergence` runs it after every tick's physics; as numpy it was
four array passes and reductions (~10 us, more with the caches cold after ``mj_step``), as one
compiled loop over ``qpos`` and ``qvel`` it is about a microsecond.
"""

from __future__ import annotations

import math

import numpy as np

from core.control.jit import IN1, kernel

#: What :func:`state_check` found.
STATE_OK = 0
STATE_NAN = 1
STATE_TOO_FAST = 2


@kernel(IN1, IN1, IN1)
def state_check(qpos: np.ndarray, qvel: np.ndarray, speed_bound: np.ndarray) -> int:
    """:data:`STATE_NAN`, :data:`STATE_TOO_FAST` or :data:`STATE_OK` for the state.

    NaN or infinity in ``qpos``, or a speed beyond its ``speed_bound`` (nv,) that is not finite,
    is NaN in the state; a finite speed beyond its bound is too fast. (A NaN speed compares
    False with its bound, so one comparison per dof catches both, as before.)
    """
    for x in qpos:
        if not math.isfinite(x):
            return STATE_NAN
    too_fast = False
    for i in range(qvel.shape[0]):
        if not abs(qvel[i]) <= speed_bound[i]:
            if not math.isfinite(qvel[i]):
                return STATE_NAN
            too_fast = True
    return STATE_TOO_FAST if too_fast else STATE_OK
