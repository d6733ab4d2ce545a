"""Where one arm's per-tick values sit in the flat buffers the fused tick kernels fill.

:mod:`core.control.tick_kernels` writes a control tick of one arm into two fresh float64
buffers instead of a dozen small arrays: the *snapshot* buffer (what an
:class:`core.sim.cell_state.ArmState` shows: joint state, torques, poses, wrenches, stiffness)
and the *dynamics* buffer (the Pinocchio terms the next tick's impedance law and the observer
read). One allocation and one compiled call per arm and phase replace ~20 small arrays and
~10 calls, whose Python cost per tick exceeds their arithmetic (docs/performance.md,
section 15). Pure constants, so that :mod:`core.sim.cell_state` can read the layout without
importing numba.

Each entry is ``(start, stop, shape)``: the field is ``buffer[start:stop].reshape(shape)``.
Matrices are row-major (C order).
"""

from __future__ import annotations

_ARM = 7  # arm joints
_PANDA = 9  # arm joints and the two finger slides


def _layout(fields: tuple[tuple[str, tuple[int, ...]], ...]) -> tuple[dict, int]:
    out, start = {}, 0
    for name, shape in fields:
        size = 1
        for n in shape:
            size *= n
        out[name] = (start, start + size, shape)
        start += size
    return out, start


#: The snapshot buffer: the fields of ArmState (q, dq, tau in [rad], [rad/s], [N m]; poses
#: (4, 4) in the board frame; wrenches (6,) at the flange, [N], [N m]; stiffness (6,)).
SNAPSHOT, SNAPSHOT_SIZE = _layout((
    ("q", (_ARM,)), ("dq", (_ARM,)), ("tau", (_ARM,)),
    ("T_board_flange", (4, 4)), ("T_board_tcp", (4, 4)), ("T_board_target", (4, 4)),
    ("wrench_estimate", (6,)), ("wrench_true", (6,)), ("stiffness", (6,)),
))

#: The dynamics buffer: the 9-dof mass matrix (9, 9) with both triangles, nle, G, D qd (7,)
#: and the TCP and flange Jacobians (6, 7), board axes (see ArmDynamics).
DYNAMICS, DYNAMICS_SIZE = _layout((
    ("M", (_PANDA, _PANDA)), ("nle", (_ARM,)), ("gravity", (_ARM,)),
    ("damping_torque", (_ARM,)), ("J_tcp", (6, _ARM)), ("J_flange", (6, _ARM)),
))

#: Offsets of the fields the kernels address (numba reads module-level ints as constants).
S_Q = SNAPSHOT["q"][0]
S_DQ = SNAPSHOT["dq"][0]
S_TAU = SNAPSHOT["tau"][0]
S_T_FLANGE = SNAPSHOT["T_board_flange"][0]
S_T_TCP = SNAPSHOT["T_board_tcp"][0]
S_T_TARGET = SNAPSHOT["T_board_target"][0]
S_WRENCH_ESTIMATE = SNAPSHOT["wrench_estimate"][0]
S_WRENCH_TRUE = SNAPSHOT["wrench_true"][0]
S_STIFFNESS = SNAPSHOT["stiffness"][0]
D_M = DYNAMICS["M"][0]
D_NLE = DYNAMICS["nle"][0]
D_GRAVITY = DYNAMICS["gravity"][0]
D_DAMPING = DYNAMICS["damping_torque"][0]
D_J_TCP = DYNAMICS["J_tcp"][0]
D_J_FLANGE = DYNAMICS["J_flange"][0]

#: The arm's addresses in MjData, one int64 array: qpos (9), qvel (9), arm actuators (7),
#: finger actuator (1).
I_QPOS, I_DOF, I_ACT, I_FINGER = 0, _PANDA, 2 * _PANDA, 2 * _PANDA + _ARM
INDEX_SIZE = I_FINGER + 1

#: The arm's constants, one float64 array: base pose (4, 4), the TCP's and flange's placements
#: in their parent joint (4, 4), joint damping (9,), then four scalars: mirror M's upper
#: triangle (1.0) or not, observer gain [1/s], control period [s], low-pass factor alpha.
C_T_BASE, C_H_TCP, C_H_FLANGE, C_DAMPING = 0, 16, 32, 48
C_MIRROR, C_GAIN, C_DT, C_ALPHA = 57, 58, 59, 60
CONSTANTS_SIZE = 61

#: The momentum observer's state, one float64 array: p0, integral, residual (7,), the last
#: tick's arm rows of M (7, 9), nle + D qd (7,) and qd (9,), and whether it has started (1.0).
O_P0, O_INTEGRAL, O_RESIDUAL, O_M_PREV = 0, 7, 14, 21
O_KNOWN_PREV, O_DQ_PREV, O_STARTED = 84, 91, 100
OBSERVER_SIZE = 101

#: The control kernel's outputs besides the torques: pose error e (6,), its rate (6,), the
#: finger opening [m] and its rate [m/s].
E_ERROR, E_RATE, E_WIDTH, E_WIDTH_RATE = 0, 6, 12, 13
ERRORS_SIZE = 14
