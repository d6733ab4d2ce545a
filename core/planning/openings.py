"""The fixtures at a layout's supports: where each clip stands, its axis and its opening u.

A planner picks support samples along the shape; this turns them into :class:`Fixture` values.
The clip's axis is the shape's tangent at the support, or the elastic rod's tangent there when
the cable lies along another direction (the beam span model). The opening faces away from the
bend's centre of curvature: a taut bend loads the clip toward that centre, so the back wall
goes there.
"""

from __future__ import annotations

import numpy as np

from core.planning.curvature import ROC_CAP_M
from core.planning.layout import Fixture, end_holder_fixture, start_holder_fixture

#: A turn at a support below this angle counts as straight when choosing the opening side.
_STRAIGHT_TURN_SIN = np.sin(np.deg2rad(1.0))


def fixtures_at_supports(
    shape: np.ndarray,
    arc: np.ndarray,
    supports: np.ndarray,
    reasons: dict[int, str],
    kappa: np.ndarray,
    *,
    support_tangents: np.ndarray | None = None,
) -> tuple[Fixture, ...]:
    """Fixtures at the inner supports with their opening directions u.

    The clip's axis is the shape's tangent at the support, or ``support_tangents`` (K, 2),
    one per support with the ends, where the cable lies along another direction there (the
    beam span model's rod).
    """
    tangent = np.gradient(shape, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    fixtures = []
    for k in range(1, supports.size - 1):
        i = int(supports[k])
        t = tangent[i] if support_tangents is None else support_tangents[k]
        left_normal = np.array([-t[1], t[0]])
        turn = _turn_sign(shape[supports[k - 1]], shape[i], shape[supports[k + 1]])
        if turn == 0.0:
            turn = float(np.sign(kappa[i])) if abs(kappa[i]) > 1.0 / ROC_CAP_M else 0.0
        # A taut bend loads the clip toward its centre of curvature, so the back wall (along -u)
        # goes there and u points away from it; straight spots default to the left normal.
        opening = -turn * left_normal if turn != 0.0 else left_normal
        fixtures.append(
            Fixture(
                id=f"F{len(fixtures) + 1}",
                position=shape[i],
                arc_length=float(arc[i]),
                opening=opening,
                reason=reasons[i],
            )
        )
    return tuple(fixtures)


def end_holder_at(shape: np.ndarray, arc: np.ndarray, supports: np.ndarray,
                  tangents: np.ndarray | None) -> Fixture:
    """The end holder at the last support (``PlanParams.end_holder``).

    Its axis is ``tangents[-1]`` (the rod's, one per support) or, without them, the shape's end
    tangent.
    """
    i = int(supports[-1])
    axis = shape[-1] - shape[-2] if tangents is None else tangents[-1]
    return end_holder_fixture(shape[i], float(arc[i]), axis)


def start_holder_at(shape: np.ndarray, arc: np.ndarray, supports: np.ndarray,
                    tangents: np.ndarray | None, fixtures: tuple[Fixture, ...]) -> Fixture:
    """The start's holder ``A0`` at the first support (``PlanParams.start_on_rod``).

    Its axis is ``tangents[0]`` (the rod's) or, without them, the shape's start tangent; its
    opening faces away from the first fixture (:func:`start_holder_fixture`).
    """
    i = int(supports[0])
    axis = shape[1] - shape[0] if tangents is None else tangents[0]
    toward = fixtures[0].position if fixtures else None
    return start_holder_fixture(shape[i], float(arc[i]), axis, toward)


def _turn_sign(prev: np.ndarray, here: np.ndarray, nxt: np.ndarray) -> float:
    """+1 for a left turn of the support polyline at ``here``, -1 right, 0 nearly straight."""
    a, b = here - prev, nxt - here
    norm = float(np.linalg.norm(a) * np.linalg.norm(b))
    if norm == 0.0:
        return 0.0
    cross = float(a[0] * b[1] - a[1] * b[0]) / norm
    return 0.0 if abs(cross) < _STRAIGHT_TURN_SIN else float(np.sign(cross))
