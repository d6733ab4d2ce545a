"""Trace a thin blob in a binary mask (a drawn stroke, a segmented cable) to its centre line.

Pipeline: connected components (ignoring specks) -> per component: skeletonize -> 8-neighbour pixel
graph -> spanning tree -> longest path (spurs fall away) -> centre-line refinement (smoothing, then
the centroid of the mask along the normal, then ends extended to the stroke's caps). With
``bridge=True`` the pieces of several components are chained by continuity of position and
direction, as needed when a cable is occluded; otherwise the largest component is traced and the
caller decides what several components mean (the image loader rejects them).

All coordinates are pixels as (col, row) floats, pixel centres at integers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import sparse
from scipy.ndimage import convolve1d
from scipy.sparse import csgraph
from skimage.morphology import skeletonize

from core.errors import ParameterError
from core.shape.curve import arc_length, resample
from core.validate import at_least, in_range, non_negative, positive

# 8-neighbour offsets (drow, dcol) covering every undirected pixel pair once.
_OFFSETS = ((0, 1), (1, 0), (1, 1), (1, -1))


@dataclass(frozen=True)
class TraceParams:
    """How a mask is traced; lengths in [px].

    Attributes:
        min_area_px: Components with fewer pixels are specks and are ignored.
        spur_px: Side branches up to this length are spurs and dropped silently; longer ones are
            reported in :attr:`StrokeTrace.branches`. None: 3 stroke widths, at least 8 px.
        loop_px: Skeleton cycles up to this perimeter are holes of a thick or ragged stroke and
            are cut; longer ones are reported in :attr:`StrokeTrace.loops`. None: 6 stroke
            widths, at least 16 px.
        smooth_px: Gaussian sigma of the centre-line smoothing along the path. None: half the
            stroke width, clipped to [1, 2] px (more would round off corners).
        bridge: Chain the pieces of several components into one path (for occlusions).
        max_gap_px: Longest gap bridged between two pieces.
        max_turn_deg: Largest angle between a piece's end direction and the gap it bridges.
    """

    min_area_px: int = 30
    spur_px: float | None = None
    loop_px: float | None = None
    smooth_px: float | None = None
    bridge: bool = False
    max_gap_px: float = 80.0
    max_turn_deg: float = 60.0

    def __post_init__(self) -> None:
        at_least("min_area_px", self.min_area_px, 1)
        for name in ("spur_px", "loop_px", "smooth_px"):
            value = getattr(self, name)
            if value is not None:
                non_negative(name, value)
        positive("max_gap_px", self.max_gap_px)
        in_range("max_turn_deg", self.max_turn_deg, 0.0, 180.0)


@dataclass(frozen=True)
class StrokeTrace:
    """The traced centre line of a mask and what the tracer noticed on the way.

    Attributes:
        points: Ordered centre line, (col, row) in [px], spaced about 1 px.  # (K, 2)
        width_px: Mean stroke width of the traced component(s), in [px].
        components: Number of connected components larger than the speck size.
        pieces: Number of component paths chained into ``points`` (1 without bridging).
        branches: Where side branches longer than the spur length leave the path.  # (B, 2)
        loops: A point on each skeleton cycle longer than the loop length.  # (L, 2)
    """

    points: np.ndarray
    width_px: float
    components: int
    pieces: int
    branches: np.ndarray
    loops: np.ndarray


@dataclass(frozen=True)
class _Piece:
    """The refined path of one component, with the diagnostics of its skeleton."""

    points: np.ndarray  # (K, 2) (col, row) px
    width_px: float
    branches: np.ndarray  # (B, 2)
    loops: np.ndarray  # (L, 2)


def stroke_components(mask: np.ndarray, min_area_px: int) -> tuple[np.ndarray, np.ndarray]:
    """Label the 8-connected components of a mask and list those that are not specks.

    Args:
        mask: Binary image, nonzero = stroke.  # (H, W)
        min_area_px: Smallest component area that counts, in [px].

    Returns:
        ``(labels, stats)``: the label image (H, W) int32 and one row
        ``[left, top, width, height, area, label]`` per kept component (image pixels), largest
        area first.  # (C, 6)
    """
    mask = np.asarray(mask)
    m = mask.view(np.uint8) if mask.dtype == bool else (mask != 0).view(np.uint8)
    m = np.ascontiguousarray(m)
    labels = np.zeros(m.shape, dtype=np.int32)
    # Labelling only the foreground's bounding box is several times faster for a thin stroke.
    left, top, w, h = cv2.boundingRect(m)
    if w == 0 or h == 0:
        return labels, np.empty((0, 6), dtype=np.int64)
    _, sub, stats, _ = cv2.connectedComponentsWithStats(
        m[top : top + h, left : left + w], connectivity=8, ltype=cv2.CV_32S
    )
    labels[top : top + h, left : left + w] = sub
    stats = stats.astype(np.int64)
    stats[:, cv2.CC_STAT_LEFT] += left
    stats[:, cv2.CC_STAT_TOP] += top
    ids = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= min_area_px)
    ids = ids[ids != 0]
    ids = ids[np.argsort(-stats[ids, cv2.CC_STAT_AREA], kind="stable")]
    return labels, np.column_stack([stats[ids], ids])


def trace_stroke(mask: np.ndarray, params: TraceParams | None = None) -> StrokeTrace:
    """Trace the centre line of a stroke in a binary mask.

    Args:
        mask: Binary image, nonzero = stroke.  # (H, W)
        params: Tracing options; defaults if None.

    Returns:
        The trace. ``points`` is empty (0, 2) when the mask holds no component above the speck
        size. Without bridging only the largest component is traced. The path runs from the end
        with the smaller column (left) to the other.
    """
    params = params or TraceParams()
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise ParameterError(f"mask must be a 2-D image, got an array of shape {mask.shape}")
    labels, comps = stroke_components(mask, params.min_area_px)
    empty = np.empty((0, 2))
    if len(comps) == 0:
        return StrokeTrace(empty, 0.0, 0, 0, empty, empty)
    chosen = comps if params.bridge else comps[:1]
    pieces = [p for p in (_trace_component(labels, row, params) for row in chosen) if len(p.points)]
    if not pieces:
        return StrokeTrace(empty, 0.0, len(comps), 0, empty, empty)
    if len(pieces) > 1:
        points, used = _chain_pieces(pieces, params)
    else:
        points, used = pieces[0].points, [0]
    if points[-1, 0] < points[0, 0]:
        points = points[::-1]
    chained = [pieces[k] for k in used]
    lengths = np.array([arc_length(p.points)[-1] for p in chained])
    widths = np.array([p.width_px for p in chained])
    return StrokeTrace(
        points=points,
        width_px=float(widths @ lengths / max(lengths.sum(), 1e-12)),
        components=len(comps),
        pieces=len(used),
        branches=np.concatenate([p.branches for p in chained]),
        loops=np.concatenate([p.loops for p in chained]),
    )


def _trace_component(labels: np.ndarray, comp: np.ndarray, params: TraceParams) -> _Piece:
    """Trace one labelled component; ``comp`` is its stats row plus its label."""
    left, top, w, h, area, label = (int(v) for v in comp)
    origin = np.array([left - 1, top - 1], dtype=float)  # crop (col, row) -> image
    # Crop with a 1 px frame so neighbour look-ups and the skeleton never touch the border.
    crop = np.zeros((h + 2, w + 2), dtype=bool)
    crop[1:-1, 1:-1] = labels[top : top + h, left : left + w] == label
    skeleton = _skeleton(crop)
    if skeleton is None:
        return _Piece(np.empty((0, 2)), 0.0, np.empty((0, 2)), np.empty((0, 2)))
    xy, graph, tree = skeleton
    width = area / (float(tree.sum()) + 1.0)
    loop = params.loop_px if params.loop_px is not None else max(16.0, 6.0 * width)
    if graph.nnz // 2 > len(xy) - 1:
        # Cycles. Holes no larger than a loop_px perimeter encloses are pen skips or ragged
        # edges: fill them and skeletonize again, or the path would detour around them.
        filled = _fill_holes(crop, loop**2 / (4.0 * math.pi))
        if filled is not crop:
            crop = filled
            xy, graph, tree = _skeleton(crop) or skeleton
    spur = params.spur_px if params.spur_px is not None else max(8.0, 3.0 * width)
    loops = _long_cycles(graph, tree, loop)
    path, branches = _longest_path(tree, spur)
    sigma = params.smooth_px if params.smooth_px is not None else min(max(1.0, 0.5 * width), 2.0)
    points = _refine(xy[path], crop, width, sigma)
    return _Piece(points + origin, width, xy[branches] + origin, xy[loops] + origin)


def _skeleton(
    crop: np.ndarray,
) -> tuple[np.ndarray, sparse.csr_matrix, sparse.csr_matrix] | None:
    """Skeletonize a one-component mask into ``(xy, graph, tree)``, or None if under 2 px.

    ``xy`` are the skeleton pixels (col, row), ``graph`` their 8-neighbour graph and ``tree`` a
    minimum spanning tree of it; only the largest connected piece of the skeleton is kept.
    """
    skel = skeletonize(crop)
    rows, cols = np.nonzero(skel)
    if len(rows) < 2:
        return None
    graph = _pixel_graph(skel, rows, cols)
    n_comp, node_comp = csgraph.connected_components(graph, directed=False)
    if n_comp > 1:  # skeletonize keeps 8-connectivity, so this is rare
        keep = node_comp == np.argmax(np.bincount(node_comp))
        graph = graph[keep][:, keep]
        rows, cols = rows[keep], cols[keep]
    xy = np.column_stack([cols, rows]).astype(float)
    return xy, graph, csgraph.minimum_spanning_tree(graph)


def _fill_holes(crop: np.ndarray, max_area_px: float) -> np.ndarray:
    """Return ``crop`` with its enclosed background regions up to ``max_area_px`` filled.

    Returns the same object when there is nothing to fill.
    """
    # 4-connected background is the correct dual of an 8-connected foreground.
    n, background, stats, _ = cv2.connectedComponentsWithStats(
        (~crop).astype(np.uint8), connectivity=4
    )
    outside = background[0, 0]  # the crop's 1 px frame is background
    small = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] <= max_area_px)
    small = small[(small != outside) & (small != 0)]
    if len(small) == 0:
        return crop
    return crop | np.isin(background, small)


def _pixel_graph(skel: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> sparse.csr_matrix:
    """Build the 8-neighbour graph of skeleton pixels, weights 1 and sqrt(2), symmetric.

    A diagonal edge is left out when a 4-neighbour path joins the same two pixels, so the
    corners of an 8-connected skeleton do not form triangles (which would read as loops).
    """
    index = np.full(skel.shape, -1, dtype=np.int32)
    index[rows, cols] = np.arange(len(rows), dtype=np.int32)
    us, vs, ws = [], [], []
    for dr, dc in _OFFSETS:
        r2, c2 = rows + dr, cols + dc
        v = index[r2, c2]
        ok = v >= 0
        if dr and dc:
            ok &= ~skel[rows, c2] & ~skel[r2, cols]
        us.append(np.flatnonzero(ok))
        vs.append(v[ok])
        ws.append(np.full(int(ok.sum()), math.hypot(dr, dc)))
    u, v, w = np.concatenate(us), np.concatenate(vs), np.concatenate(ws)
    n = len(rows)
    return sparse.csr_matrix(
        (np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))), shape=(n, n)
    )


def _long_cycles(graph: sparse.csr_matrix, tree: sparse.csr_matrix, loop_px: float) -> np.ndarray:
    """Return one node on each cycle of ``graph`` longer than ``loop_px``, (L,) node indices.

    Every edge outside the spanning tree closes exactly one cycle: the tree path between its
    ends plus the edge itself.
    """
    if graph.nnz // 2 == graph.shape[0] - 1:  # a connected graph with V - 1 edges is a tree
        return np.empty(0, dtype=np.int64)
    full = sparse.triu(graph, k=1).tocoo()
    span = sparse.triu(tree + tree.T, k=1).tocsr()
    in_tree = np.asarray(span[full.row, full.col]).ravel() > 0
    out: list[int] = []
    for u, v, w in zip(full.row[~in_tree], full.col[~in_tree], full.data[~in_tree], strict=True):
        dist = csgraph.dijkstra(tree, directed=False, indices=int(u), limit=loop_px)
        if dist[v] + w > loop_px:
            out.append(int(u))
    return np.asarray(out, dtype=np.int64)


def _longest_path(tree: sparse.csr_matrix, spur_px: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the tree's longest path (node indices, end to end) and the roots of long branches.

    The longest path of a tree is found by two sweeps: the farthest node from any node is one
    end, the farthest node from that end is the other. Every other node hangs off the path on a
    side branch; a branch reaching farther than ``spur_px`` from the path is reported by the
    path node it leaves from.
    """
    d0 = csgraph.dijkstra(tree, directed=False, indices=0)
    a = int(np.argmax(np.where(np.isfinite(d0), d0, -1.0)))
    da, pred = csgraph.dijkstra(tree, directed=False, indices=a, return_predecessors=True)
    b = int(np.argmax(np.where(np.isfinite(da), da, -1.0)))
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    path = np.asarray(path[::-1], dtype=np.int64)
    if len(path) == tree.shape[0]:  # no side branches at all
        return path, np.empty(0, dtype=np.int64)
    dist, _, source = csgraph.dijkstra(
        tree, directed=False, indices=path, min_only=True, return_predecessors=True
    )
    far = np.isfinite(dist) & (dist > spur_px)
    return path, np.unique(source[far])


def _smooth(points: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian-smooth a path along its index, padding by point reflection at the ends.

    Point reflection (``2 p0 - p_k``) keeps straight paths and their end points exactly.
    """
    if sigma <= 0.0 or len(points) < 3:
        return points.copy()
    radius = int(min(math.ceil(3.0 * sigma), len(points) - 1))
    k = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (k / sigma) ** 2)
    kernel /= kernel.sum()
    head = 2.0 * points[0] - points[radius:0:-1]
    tail = 2.0 * points[-1] - points[-2 : -radius - 2 : -1]
    padded = np.concatenate([head, points, tail])
    return convolve1d(padded, kernel, axis=0, mode="nearest")[radius:-radius]


def _normals(points: np.ndarray) -> np.ndarray:
    """Return unit normals (K, 2) of a path from its central-difference tangents."""
    t = np.gradient(points, axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    return np.column_stack([-t[:, 1], t[:, 0]])


def _sample(mask: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Bilinear samples of a float mask at (col, row) points of any leading shape, 0 outside."""
    flat = xy.reshape(-1, 2).astype(np.float32)
    n = len(flat)
    # cv2.remap wants maps shaped like an image, each side below 32767.
    cols = 1024
    rows = -(-n // cols)
    maps = np.zeros((rows * cols, 2), dtype=np.float32)
    maps[:n] = flat
    maps = maps.reshape(rows, cols, 2)
    values = cv2.remap(
        mask,
        maps[..., 0],
        maps[..., 1],
        interpolation=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=0.0,
    )
    return values.reshape(-1)[:n].reshape(xy.shape[:-1])


def _refine(path_xy: np.ndarray, crop: np.ndarray, width: float, sigma: float) -> np.ndarray:
    """Move an ordered skeleton path onto the stroke's centre line.

    The path is resampled to 1 px and smoothed; each point then moves along its normal to the
    centroid of the stroke's cross-section (the run of mask pixels through it), the offsets
    smoothed again. Thinning leaves the ends ragged, so half a width is trimmed from each end
    and the path re-extended along its tangent to the centre of the stroke's rounded cap.
    """
    if len(path_xy) < 2:
        return path_xy.astype(float)
    pts = _smooth(resample(path_xy, 1.0), sigma)
    maskf = crop.astype(np.float32)
    normal = _normals(pts)
    # Half a width to either side, plus room for the skeleton's own offset from the centre.
    reach = math.ceil(0.5 * width + 2.0)
    u = np.arange(-reach, reach + 0.25, 0.5)
    centre = len(u) // 2
    inside = _sample(maskf, pts[:, None, :] + u[None, :, None] * normal[:, None, :]) >= 0.5
    # Keep only the run of inside samples that contains the path point.
    outside = ~inside
    left_edge = np.where(
        outside[:, :centre].any(axis=1), centre - np.argmax(outside[:, centre - 1 :: -1], axis=1), 0
    )
    right_edge = np.where(
        outside[:, centre + 1 :].any(axis=1),
        centre + 1 + np.argmax(outside[:, centre + 1 :], axis=1),
        len(u),
    )
    idx = np.arange(len(u))[None, :]
    run = inside & (idx >= left_edge[:, None]) & (idx < right_edge[:, None])
    run &= inside[:, centre : centre + 1]
    count = run.sum(axis=1)
    offset = np.where(count > 0, (run * u[None, :]).sum(axis=1) / np.maximum(count, 1), 0.0)
    offset = np.clip(_smooth(offset[:, None], sigma)[:, 0], -0.5 * width, 0.5 * width)
    pts = pts + offset[:, None] * normal
    section = 0.5 * count  # cross-section width at each point, in [px]
    trim = min(math.ceil(0.5 * width), (len(pts) - 3) // 4)
    if trim > 0:
        pts, section = pts[trim:-trim], section[trim:-trim]
    head = _cap_end(pts[::-1], section[::-1], maskf)
    tail = _cap_end(pts, section, maskf)
    return np.concatenate([head[::-1], tail[len(pts) :]]) if len(head) and len(tail) else pts


def _cap_end(pts: np.ndarray, section: np.ndarray, maskf: np.ndarray) -> np.ndarray:
    """Move the last end of ``pts`` along its tangent to the centre of the stroke's cap.

    The cap centre is taken half the local stroke width short of where the mask ends along the
    tangent (a round cap); the path is extended to it at 1 px steps, or cut back to it.

    Returns:
        ``pts`` with its last end adjusted (earlier points unchanged when extended).  # (K', 2)
    """
    look = min(len(pts) - 1, 4)
    end = pts[-1]
    direction = end - pts[-1 - look]
    norm = float(np.linalg.norm(direction))
    if norm == 0.0:
        return pts
    direction /= norm
    half = 0.5 * float(np.median(section[-max(1, 3 * look) :]))
    reach = 4.0 * half + 4.0
    t = np.arange(0.0, reach, 0.25)
    outside = _sample(maskf, end[None, :] + t[:, None] * direction[None, :]) < 0.5
    edge = float(t[np.argmax(outside)]) if outside.any() else reach
    extra = edge - half
    if extra >= 0.0:
        steps = np.arange(1.0, extra + 1e-9, 1.0)
        if extra > 0.0 and (len(steps) == 0 or steps[-1] < extra - 1e-9):
            steps = np.append(steps, extra)
        return np.concatenate([pts, end + steps[:, None] * direction])
    # The path overshoots the cap centre: drop what lies beyond it, end exactly on it.
    target = end + extra * direction
    along = (pts - target) @ direction
    keep = np.flatnonzero(along < 0.0)
    cut = keep[-1] + 1 if len(keep) >= 2 else 2
    return np.concatenate([pts[:cut], target[None, :]])


def _chain_pieces(pieces: list[_Piece], params: TraceParams) -> tuple[np.ndarray, list[int]]:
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
    pieces: list[_Piece], partner: np.ndarray, start: int, free_side: int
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
