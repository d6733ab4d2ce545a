"""Chaining the traced pieces of several mask components into one path (occlusions).

When an arm hides part of a cable, the mask falls into pieces. Their ends are joined by
continuity of position and direction, cheapest gap first, and each gap is filled by a cubic that
continues both sides. Coordinates are pixels as (col, row) floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from core.shape.curve import arc_length

if TYPE_CHECKING:
    from core.shape.skeleton import TraceParams


@dataclass(frozen=True)
class StrokePiece:
    """The refined path of one component, with the diagnostics of its skeleton."""

    points: np.ndarray  # (K, 2) (col, row) px
    width_px: float
    branches: np.ndarray  # (B, 2)
    loops: np.ndarray  # (L, 2)


def chain_pieces(pieces: list[StrokePiece], params: TraceParams) -> tuple[np.ndarray, list[int]]:
    """Join piece paths end to end by continuity of position and direction.

    Every pair of ends of different pieces closer than ``max_gap_px``, whose gap leaves both
    ends within ``max_turn_deg`` of their directions, is a candidate; candidates are taken
    cheapest first (gap length, penalised by turning) as long as each end is used once and no
    cycle forms. Of the resulting chains the longest (with its bridges) is returned, each gap
    filled by a cubic continuing both sides (:func:`_bridge`).
    """
    n = len(pieces)
    end_xy = np.empty((2 * n, 2))
    end_dir = np.empty((2 * n, 2))
    for k, piece in enumerate(pieces):
        p = piece.points
        look = min(len(p) - 1, max(3, int(2 * piece.width_px)))
        for side, (end, inner) in enumerate(((p[0], p[look]), (p[-1], p[-1 - look]))):
            d = end - inner
            end_xy[2 * k + side] = end
            end_dir[2 * k + side] = d / max(float(np.linalg.norm(d)), 1e-12)
    # All end pairs at once: gap vectors e -> f, their lengths and both turning cosines.
    gap = end_xy[None, :, :] - end_xy[:, None, :]
    dist = np.linalg.norm(gap, axis=2)
    unit = gap / np.maximum(dist, 1e-12)[..., None]
    cos_e = np.einsum("ek,efk->ef", end_dir, unit)
    cos_f = -np.einsum("fk,efk->ef", end_dir, unit)
    touching = dist < 1e-9  # ends that meet need no direction check
    cos_e[touching], cos_f[touching] = 1.0, 1.0
    cos_max = math.cos(math.radians(params.max_turn_deg))
    piece = np.arange(2 * n) // 2
    ok = (
        (piece[:, None] < piece[None, :])  # each pair once, never a piece with itself
        & (dist <= params.max_gap_px)
        & (cos_e >= cos_max)
        & (cos_f >= cos_max)
    )
    e_idx, f_idx = np.nonzero(ok)
    cost = dist[ok] * (3.0 - cos_e[ok] - cos_f[ok])  # gap length, penalised by turning
    candidates = sorted(zip(cost.tolist(), e_idx.tolist(), f_idx.tolist(), strict=True))
    partner = np.full(2 * n, -1)
    root = list(range(n))

    def find(k: int) -> int:
        while root[k] != k:
            root[k] = root[root[k]]
            k = root[k]
        return k

    for _, e, f in candidates:
        if partner[e] >= 0 or partner[f] >= 0 or find(e // 2) == find(f // 2):
            continue
        partner[e], partner[f] = f, e
        root[find(e // 2)] = find(f // 2)
    chains = []
    for k in range(n):
        # Start a chain at a piece with a free end; chains are paths, so each has two.
        for side in (0, 1):
            if partner[2 * k + side] < 0 and all(k not in c for c, _ in chains):
                chains.append(_walk_chain(pieces, partner, k, side))
    best_order, best_points = max(chains, key=lambda c: float(arc_length(c[1])[-1]))
    return best_points, best_order


def _walk_chain(
    pieces: list[StrokePiece], partner: np.ndarray, start: int, free_side: int
) -> tuple[list[int], np.ndarray]:
    """Follow bridges from a piece's free end; returns the piece order and the joined points."""
    order, parts = [], []
    k, entry_side = start, free_side
    while True:
        pts = pieces[k].points if entry_side == 0 else pieces[k].points[::-1]
        order.append(k)
        parts.append(pts)
        exit_end = 2 * k + (1 - entry_side)
        nxt = int(partner[exit_end])
        if nxt < 0:
            break
        nk, nside = nxt // 2, nxt % 2
        nxt_pts = pieces[nk].points if nside == 0 else pieces[nk].points[::-1]
        parts.append(_bridge(pts, nxt_pts))
        k, entry_side = nk, nside
    return order, np.concatenate(parts)


def _bridge(before: np.ndarray, after: np.ndarray, context_px: float = 20.0) -> np.ndarray:
    """Return points strictly between two path ends, at about 1 px, continuing both sides.

    A cubic in arc length is fitted through the last ``context_px`` of ``before`` and the
    first of ``after`` (the gap's length taken as the chord), so the bridge keeps the
    position, direction and bending of both sides.
    """
    p0, p1 = before[-1], after[0]
    gap = float(np.linalg.norm(p1 - p0))
    if gap < 1.0:
        return np.empty((0, 2))
    s_before = arc_length(before[::-1])
    s_after = arc_length(after)
    tail = before[::-1][s_before <= context_px][::-1]
    head = after[s_after <= context_px]
    s = np.concatenate([-s_before[: len(tail)][::-1], gap + s_after[: len(head)]])
    xy = np.concatenate([tail, head])
    s_new = np.linspace(0.0, gap, math.ceil(gap) + 1)[1:-1]
    # Polynomial.fit maps s to [-1, 1] internally, which keeps the fit well conditioned.
    fit = [np.polynomial.Polynomial.fit(s, xy[:, k], deg=min(3, len(s) - 1)) for k in (0, 1)]
    return np.column_stack([f(s_new) for f in fit])
