"""A synthetic, kinematic clip-fixing run over a layout: no physics, for replay and benchmarks.

It exercises everything the Execution panel shows (frames at a fixed rate, the skill's node
sequence per fixture, a push-in force profile, the cable settling into each clip) without the
simulator. The arms hold the Panda's ready pose; the cable lies along the desired shape, offset
along each fixture's opening u until that fixture's push-in seats it. Its nodes are named like
the clip-fixing skill's primitives so stepping works as on a real run. It is labelled
"synthetic" wherever the workbench offers it.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from core.planning.layout import Layout
from core.shape.curve import resample
from workbench.recording import Frame, Recording
from workbench.status_trace import fixture_tangent

READY_Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.04, 0.04])  # (9,)
#: (node, duration [s]) of one clip's fixing, in the skill's order.
PHASES: tuple[tuple[str, float], ...] = (
    ("shape_tracking", 0.8),
    ("pre_contact_stretching", 0.5),
    ("contact_establishment", 0.6),
    ("push_in", 0.6),
    ("success", 0.2),
)
OFFSET_M = 0.03  # cable offset along u before its clip is fixed
BUMP_SIGMA_M = 0.015  # extent of that offset along the cable (narrow: clips may be 4 cm apart)
CLIP_HEIGHT_M = 0.015  # cable height above M while it rests in a clip
TENSION_N = 3.0
PEAK_PUSH_N = 10.5
CONTACT_N = 5.5


def synthetic_frames(layout: Layout, rate_hz: float = 30.0, vertices: int = 81) -> Iterator[Frame]:
    """Frames of the synthetic run at ``rate_hz``, fixtures fixed in order along the shape."""
    cable = resample(layout.points, layout.length / (vertices - 1))[:vertices]
    n_cable = len(cable)
    s_cable = np.linspace(0.0, layout.length, n_cable)
    offsets = np.zeros((n_cable, 2))
    weights = []
    for fx in layout.fixtures:
        w = np.exp(-0.5 * ((s_cable - fx.arc_length) / BUMP_SIGMA_M) ** 2)
        weights.append(w)
        offsets += w[:, None] * OFFSET_M * fx.opening
    dt = 1.0 / rate_hz
    t = 0.0
    seated = np.zeros(len(layout.fixtures))
    for k, fx in enumerate(layout.fixtures):
        tangent = fixture_tangent(layout, fx)
        u3 = np.array([fx.opening[0], fx.opening[1], 0.0])
        for node, duration in PHASES:
            steps = max(1, round(duration * rate_hz))
            for i in range(steps):
                phase = (i + 1) / steps
                tension, f_u = _force_profile(node, phase)
                if node == "push_in":
                    seated[k] = phase
                force = -tension * tangent + f_u * u3
                remaining = offsets.copy()
                for j, w in enumerate(weights):
                    remaining -= seated[j] * w[:, None] * OFFSET_M * layout.fixtures[j].opening
                xyz = np.column_stack([cable + remaining, np.full(n_cable, CLIP_HEIGHT_M)])
                yield Frame(
                    t=t,
                    q_leader=READY_Q,
                    q_follower=READY_Q,
                    wrench_leader=np.concatenate([force, np.zeros(3)]),
                    wrench_follower=np.concatenate([-force, np.zeros(3)]),
                    cable_board=xyz,
                    node=node,
                )
                t += dt


def _force_profile(node: str, phase: float) -> tuple[float, float]:
    """(tension [N], f_u [N]) of the leader at ``phase`` in [0, 1] of ``node``."""
    if node == "shape_tracking":
        return 0.0, 0.0
    if node == "pre_contact_stretching":
        return TENSION_N * phase, 0.0
    if node == "contact_establishment":
        return TENSION_N, CONTACT_N * phase**2
    if node == "push_in":
        # The snap: force climbs to the jaws' peak, then drops below F_c once the lips pass.
        rise = PEAK_PUSH_N * np.sin(np.pi * min(phase / 0.7, 1.0) / 2)
        return TENSION_N, float(rise if phase < 0.7 else PEAK_PUSH_N * (1 - phase) / 0.3 * 0.4)
    return TENSION_N, 0.0


def synthetic_recording(layout: Layout, rate_hz: float = 30.0) -> Recording:
    """The whole synthetic run as a recording."""
    return Recording.from_frames(synthetic_frames(layout, rate_hz))
