"""Regenerate the bundled example shapes (deterministic): ``python assets/shapes/make_examples.py``.

Like the paper's Fig. exp_placing, one hand-drawn stroke and one polyline, both on a
0.7 m x 0.4 m harness board:

- ``drawn_stroke.png``: a dark pen stroke with 3 bends on light paper, 1 mm per pixel
  (load with ``--scale 0.001``), drawn with OpenCV plus slight tremor, pen-width and paper noise.
- ``polyline.csv`` / ``polyline.json`` / ``polyline.svg``: the same 6-vertex polyline with 4
  corners, in [m] (the SVG in mm user units with a 700 x 400 viewBox: ``--scale 0.001``).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from scipy.interpolate import CubicSpline

HERE = Path(__file__).resolve().parent
BOARD_PX = (700, 400)  # (width, height) at 1 mm/px
SEED = 20240521

# Polyline vertices, board frame (x right, y up) in [m].
POLYLINE_M = np.array(
    [[0.08, 0.10], [0.24, 0.10], [0.31, 0.27], [0.45, 0.30], [0.54, 0.14], [0.63, 0.29]]
)

# Knots of the drawn stroke, board frame in [mm]: spans about 500 x 230 mm with 3 bends.
STROKE_KNOTS_MM = np.array(
    [[100, 160], [150, 270], [215, 300], [270, 200], [320, 105], [390, 95], [440, 200],
     [490, 300], [550, 290], [600, 170]]
)


def drawn_stroke(rng: np.random.Generator) -> np.ndarray:
    """Render the hand-drawn-looking stroke as an 8-bit grey image (H, W)."""
    width, height = BOARD_PX
    spline = CubicSpline(np.linspace(0.0, 1.0, len(STROKE_KNOTS_MM)), STROKE_KNOTS_MM)
    t = np.linspace(0.0, 1.0, 1500)
    xy = spline(t)
    # Hand tremor: a slow wobble plus a little fast jitter, both across the stroke.
    tangent = np.gradient(xy, axis=0)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    wobble = 1.5 * np.sin(2 * np.pi * 7 * t + 0.4) + np.convolve(
        rng.normal(0.0, 0.6, len(t)), np.ones(15) / 15, mode="same"
    )
    xy = xy + wobble[:, None] * normal
    # Paper: light grey with a soft illumination gradient and sensor noise.
    cols, rows = np.meshgrid(np.arange(width), np.arange(height))
    paper = 232.0 + 12.0 * (cols / width) - 8.0 * (rows / height)
    image = np.clip(paper + rng.normal(0.0, 3.0, paper.shape), 0, 255).astype(np.uint8)
    # Pen: width varies slowly between about 3 and 6 px.
    pen = 4.5 + 1.2 * np.sin(2 * np.pi * 3 * t + 1.0)
    px = np.column_stack([xy[:, 0], height - 1 - xy[:, 1]])  # board mm -> (col, row)
    shift = 4
    fixed = np.round(px * (1 << shift)).astype(np.int32)
    for k in range(len(fixed) - 1):
        cv2.line(
            image,
            tuple(int(v) for v in fixed[k]),
            tuple(int(v) for v in fixed[k + 1]),
            color=int(35 + rng.integers(0, 15)),
            thickness=int(round(pen[k])),
            lineType=cv2.LINE_AA,
            shift=shift,
        )
    return image


def polyline_svg(points_m: np.ndarray) -> str:
    """The polyline as an SVG in mm user units on a 700 x 400 mm canvas (y down)."""
    width, height = BOARD_PX
    coords = " ".join(f"{x * 1000:g},{height - y * 1000:g}" for x, y in points_m)
    return (
        '<svg xmlns="http://www.w3.org/2000/svg" width="700mm" height="400mm" '
        f'viewBox="0 0 {width} {height}">\n'
        f'  <polyline points="{coords}" fill="none" stroke="black" stroke-width="3"/>\n'
        "</svg>\n"
    )


def main() -> None:
    """Write every example next to this script."""
    rng = np.random.default_rng(SEED)
    cv2.imwrite(str(HERE / "drawn_stroke.png"), drawn_stroke(rng))
    rows = "".join(f"{x:g},{y:g}\n" for x, y in POLYLINE_M)
    (HERE / "polyline.csv").write_text("x,y\n" + rows)
    (HERE / "polyline.json").write_text(json.dumps({"points": POLYLINE_M.tolist()}) + "\n")
    (HERE / "polyline.svg").write_text(polyline_svg(POLYLINE_M))


if __name__ == "__main__":
    main()
