"""Cable perception on 640x480 overhead renders: frame rate and accuracy against the simulator.

Each scenario renders the work cell's board and overhead camera with the simulated cable (and
gripper-like boxes hiding part of it, or in ``cell-wrist`` the full cell with the leader's hand
over the cable; in ``raised-2cm`` and ``sagging`` the cable hangs off the board) once, colour
and depth; the tracker then runs on that image repeatedly, without and with the depth image.
Timings exclude the render. Targets (issue 5): >= 60 frames/s for segmentation + ordering,
mean error <= 2 mm and max <= 6 mm unoccluded, ends within 1 cm with 30% hidden.

Columns: ``seg`` the HSV segmentation alone, ``order`` segmentation + tracing into one ordered
path (skeleton, spurs, bridging), ``full`` everything :meth:`CableTracker.observe` does (also the
board-plane mapping, spline and resampling); fps from the median wall time, and ``full cpu``
from the median CPU time of this process, which other load on a shared machine does not
inflate (the load average is printed with the table). Errors in [mm]: ``mean``
and ``max`` over both directions between the observed and true centre lines, ``seen max`` only
the observed (not bridged) points against the truth, ``head``/``tail`` the end distances;
all of these are the plane mapping's, without depth. With the depth image (``observe(...,
depth_m=...)``): ``depth fps`` from the median wall time, ``d mean``/``d max`` the same (x, y)
errors as ``mean``/``max``, and ``z mean``/``z max`` the centre-line height's absolute error
(:func:`core.perception.rig.height_error`), all points including bridges.

``--size WxH`` renders and tracks at a smaller image of the same field of view, and
``--no-shadows`` without shadows and reflections (:func:`core.perception.rgbd.look_renderer`),
to find the cheapest look that keeps the 2 mm accuracy; ``render ms`` is the median wall time
of one colour + depth render. ``--only`` picks scenarios.

Usage: python bench/perception_bench.py [--frames N] [--size 640x480] [--no-shadows]
[--only NAME ...] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Callable

import core  # noqa: F401  (sets MUJOCO_GL=egl before mujoco is imported)

# isort: split
import numpy as np

from core.perception.rig import (
    CableRig,
    Occluder,
    height_error,
    point_to_polyline,
    sine_layout,
    tracking_error,
)
from core.shape.skeleton import trace_stroke
from core.sim.cable import CableParams
from core.sim.scene import BoardParams

BOARD = BoardParams()
_SINE = sine_layout(BOARD, 0.13, 1.5)
_DIAGONAL = np.column_stack(
    [np.linspace(0.02, 0.68, 200), np.linspace(0.02, 0.38, 200), np.full(200, 0.002)]
)
_SAGGING = sine_layout(BOARD, 0.13, 1.5)
_SAGGING[:, 2] = 0.005 + 0.03 * np.linspace(-1.0, 1.0, len(_SAGGING)) ** 2  # 3.5 cm to 5 mm
_WRIST_OVER_CABLE = {"leader": np.array([0.0, 0.6, 0.0, -2.4, 0.0, 3.0, 0.8])}
SCENARIOS: dict[str, Callable[[], CableRig]] = {
    "sine": lambda: CableRig.board_only(_SINE, board=BOARD),
    "tight-sine": lambda: CableRig.board_only(sine_layout(BOARD, 0.08, 2.5), board=BOARD),
    "diagonal": lambda: CableRig.board_only(
        _DIAGONAL, CableParams(length_m=0.75, n_segments=30), board=BOARD
    ),
    "one-gripper": lambda: CableRig.board_only(
        _SINE, occluders=(Occluder((0.35, 0.13, 0.06), (0.075, 0.07, 0.03)),), board=BOARD
    ),
    "two-grippers": lambda: CableRig.board_only(
        _SINE,
        occluders=(
            Occluder((0.215, 0.245, 0.06), (0.055, 0.06, 0.03)),
            Occluder((0.485, 0.155, 0.06), (0.055, 0.06, 0.03)),
        ),
        board=BOARD,
    ),
    "cell-wrist": lambda: CableRig.work_cell(_SINE, _WRIST_OVER_CABLE, board=BOARD),
    "raised-2cm": lambda: CableRig.board_only(
        sine_layout(BOARD, 0.13, 1.5, height_m=0.022), board=BOARD
    ),
    "sagging": lambda: CableRig.board_only(_SAGGING, board=BOARD),
}


def median_s(fn: Callable[[], object], frames: int) -> tuple[float, float]:
    """Median wall and CPU time of ``fn`` over ``frames`` calls after one warm-up, in [s]."""
    fn()
    wall, cpu = [], []
    for _ in range(frames):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def run_scenario(
    name: str, frames: int, size_px: tuple[int, int] | None = None, shadows: bool = True
) -> dict:
    """Render one scenario, time the tracker on it and compare with the cable's vertices."""
    with SCENARIOS[name]() as rig:
        if size_px is not None or not shadows:
            rig.set_image_size(size_px or rig.size_px, shadows=shadows)
        rgb, depth = rig.render_rgbd()
        t_render, _ = median_s(rig.render_rgbd, max(3, frames // 20))
        truth = rig.vertices_board()
        hidden = rig.hidden_fraction()
        tracker = rig.tracker()
    obs = tracker.observe(rgb, head_hint_board=truth[0])
    err = tracking_error(obs.points_board, truth)
    seen = point_to_polyline(obs.points_board[obs.observed, :2], truth[:, :2])
    t_seg, _ = median_s(lambda: tracker.segment(rgb), frames)
    t_order, _ = median_s(
        lambda: trace_stroke(tracker.segment(rgb), tracker.trace_params), frames
    )
    t_full, c_full = median_s(lambda: tracker.observe(rgb, head_hint_board=truth[0]), frames)
    with_depth = tracker.observe(rgb, head_hint_board=truth[0], depth_m=depth)
    depth_err = tracking_error(with_depth.points_board, truth)
    z_err = height_error(with_depth.points_board, truth)
    t_depth, _ = median_s(
        lambda: tracker.observe(rgb, head_hint_board=truth[0], depth_m=depth), frames
    )
    return {
        "scenario": name,
        "size_px": list(rgb.shape[1::-1]),
        "shadows": shadows,
        "render_ms": 1e3 * t_render,
        "hidden": hidden,
        "coverage": obs.coverage,
        "pieces": obs.pieces,
        "seg_fps": 1.0 / t_seg,
        "order_fps": 1.0 / t_order,
        "full_fps": 1.0 / t_full,
        "full_cpu_fps": 1.0 / c_full,
        "full_ms": 1e3 * t_full,
        "mean_mm": 1e3 * err.mean_m,
        "max_mm": 1e3 * err.max_m,
        "seen_max_mm": 1e3 * float(seen.max()),
        "head_mm": 1e3 * err.head_m,
        "tail_mm": 1e3 * err.tail_m,
        "depth_fps": 1.0 / t_depth,
        "depth_ms": 1e3 * t_depth,
        "depth_mean_mm": 1e3 * depth_err.mean_m,
        "depth_max_mm": 1e3 * depth_err.max_m,
        "z_mean_mm": 1e3 * z_err.mean_m,
        "z_max_mm": 1e3 * z_err.max_m,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=200, help="timed frames per scenario")
    parser.add_argument("--json", action="store_true", help="print JSON rows instead of a table")
    parser.add_argument("--size", default=None, help="image size WxH in [px] (default 640x480)")
    parser.add_argument("--only", nargs="+", choices=sorted(SCENARIOS), help="scenarios to run")
    parser.add_argument("--no-shadows", action="store_true",
                        help="render without shadows and reflections (a cheap look)")
    args = parser.parse_args()
    size = None if args.size is None else tuple(int(v) for v in args.size.lower().split("x"))
    rows = [run_scenario(name, args.frames, size, not args.no_shadows)
            for name in args.only or SCENARIOS]
    load = os.getloadavg()[0]
    if args.json:
        print(json.dumps({"load_average_1min": load, "cpus": os.cpu_count(), "rows": rows},
                         indent=1))
        return
    w, h = rows[0]["size_px"]
    print(f"load average {load:.2f} on {os.cpu_count()} CPUs; {w}x{h}, {args.frames} frames, "
          f"shadows {'off' if args.no_shadows else 'on'}")
    print(
        f"{'scenario':<13} {'render ms':>9} {'hidden':>6} {'cover':>6} {'pcs':>3} {'seg fps':>8} "
        f"{'order fps':>9} {'full fps':>8} {'full cpu':>8} {'mean':>6} {'max':>6} "
        f"{'seen max':>8} {'head':>5} {'tail':>5} {'depth fps':>9} {'d mean':>6} {'d max':>6} "
        f"{'z mean':>6} {'z max':>6}"
    )
    for r in rows:
        print(
            f"{r['scenario']:<13} {r['render_ms']:>9.1f} {r['hidden']:>6.1%} "
            f"{r['coverage']:>6.1%} {r['pieces']:>3} "
            f"{r['seg_fps']:>8.0f} {r['order_fps']:>9.0f} {r['full_fps']:>8.0f} "
            f"{r['full_cpu_fps']:>8.0f} "
            f"{r['mean_mm']:>6.2f} {r['max_mm']:>6.1f} {r['seen_max_mm']:>8.2f} "
            f"{r['head_mm']:>5.1f} {r['tail_mm']:>5.1f} {r['depth_fps']:>9.0f} "
            f"{r['depth_mean_mm']:>6.2f} {r['depth_max_mm']:>6.1f} {r['z_mean_mm']:>6.2f} "
            f"{r['z_max_mm']:>6.2f}"
        )


if __name__ == "__main__":
    main()
