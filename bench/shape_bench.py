"""Time the desired-shape input layer: stroke tracing and shape loading (not a test).

Prints a table of the best and median wall times over repeated runs, in [ms]:

- ``trace``: :func:`core.shape.skeleton.trace_stroke` on a binary mask of a 5 px wave stroke;
- ``load png``: :func:`core.shape.loaders.load_shape_bytes` on the same stroke as a grey PNG
  (header check, decode, Otsu, closing, tracing, pixel-to-board mapping, validation);
- ``self-intersection``: :func:`core.shape.curve.find_self_intersection` on a spiral.

Run: ``.venv/bin/python bench/shape_bench.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import cv2
import numpy as np

from core.shape.curve import find_self_intersection
from core.shape.loaders import load_shape_bytes
from core.shape.skeleton import trace_stroke


def wave_mask(width: int, height: int) -> np.ndarray:
    """A uint8 mask with a 5 px stroke of three bends across most of the image."""
    t = np.linspace(0.0, 1.0, 3000)
    curve = np.column_stack(
        [0.1 * width + 0.8 * width * t, 0.5 * height + 0.3 * height * np.sin(3 * np.pi * t)]
    )
    mask = np.zeros((height, width), np.uint8)
    cv2.polylines(mask, [np.round(curve * 16).astype(np.int32)], False, 255, 5, shift=4)
    return mask


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(best, median) wall time of ``fn`` in [ms] after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * min(times), 1e3 * float(np.median(times))


def main() -> None:
    """Run every case and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    rows = []
    for width, height in ((640, 480), (1000, 600)):
        mask = wave_mask(width, height)
        trace = timed(lambda m=mask > 0: trace_stroke(m), args.repeats)
        rows.append((f"trace {width}x{height}", *trace))
        ok, png = cv2.imencode(".png", 255 - (mask // 255) * 200)
        assert ok
        data = png.tobytes()
        load = timed(lambda d=data: load_shape_bytes(d, "bench.png", 0.001), args.repeats)
        rows.append((f"load png {width}x{height}", *load))
    for n in (10_000, 100_000):
        theta = np.linspace(0.0, 20.0 * np.pi, n)
        spiral = (0.1 + 0.01 * theta)[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])
        rows.append(
            (f"self-intersection {n} pts", *timed(lambda s=spiral: find_self_intersection(s), 5))
        )
    print(f"{'case':<30} {'best ms':>9} {'median ms':>10}")
    for name, best, median in rows:
        print(f"{name:<30} {best:>9.2f} {median:>10.2f}")


if __name__ == "__main__":
    main()
