"""Trace a thin blob in a binary mask (a drawn stroke, a segmented cable) to its centre line.

Pipeline: connected components (ignoring specks) -> per component: skeletonize -> 8-neighbour pixel
graph -> spanning tree -> longest path (spurs fall away) -> centre-line refinement (smoothing, then
the centroid of the mask along the normal, then ends extended to the stroke's caps:
:mod:`core.shape.centreline`). With ``bridge=True`` the pieces of several components are chained
by continuity of position and direction (:mod:`core.shape.piece_chain`), as needed when a cable
is occluded; otherwise the largest component is traced and the
caller decides what several components mean (the image loader rejects them).

All coordinates are pixels as (col, row) floats, pixel centres at integers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from skimage.morphology import skeletonize

from core.errors import ParameterError
from core.shape.centreline import refine_centreline
from core.shape.curve import arc_length
from core.shape.piece_chain import StrokePiece, chain_pieces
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
        points, used = chain_pieces(pieces, params)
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


def _trace_component(labels: np.ndarray, comp: np.ndarray, params: TraceParams) -> StrokePiece:
    """Trace one labelled component; ``comp`` is its stats row plus its label."""
    left, top, w, h, area, label = (int(v) for v in comp)
    origin = np.array([left - 1, top - 1], dtype=float)  # crop (col, row) -> image
    # Crop with a 1 px frame so neighbour look-ups and the skeleton never touch the border.
    crop = np.zeros((h + 2, w + 2), dtype=bool)
    crop[1:-1, 1:-1] = labels[top : top + h, left : left + w] == label
    skeleton = _skeleton(crop)
    if skeleton is None:
        return StrokePiece(np.empty((0, 2)), 0.0, np.empty((0, 2)), np.empty((0, 2)))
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
    points = refine_centreline(xy[path], crop, width, sigma)
    return StrokePiece(points + origin, width, xy[branches] + origin, xy[loops] + origin)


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
