"""Regenerate the routing demo shape (deterministic): ``python assets/shapes/make_route_demo.py``.

``route_demo.csv``: a drawn stroke for ``clipwright route`` (the paper's "Cable Routing"
experiment): it starts near the board's left edge heading along +x, where the assistive fixture
and the cable's reserve are, and bends four times across the 0.7 m x 0.4 m board. With the
route command's default fixture spacing (l_g = 0.13 m) the planner gives it exactly 4 fixtures,
at least 0.16 m apart, all within both arms' reach. Points in [m], board frame, one ``x,y`` row
each.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

HERE = Path(__file__).resolve().parent
#: Knots of the stroke in [m]: a level start, then up, down, down and up again.
KNOTS_M = np.array([[0.05, 0.2], [0.22, 0.2], [0.34, 0.32], [0.46, 0.2], [0.58, 0.08],
                    [0.66, 0.2]])
SAMPLES = 700


def route_demo() -> np.ndarray:
    """The stroke (N, 2) in [m]: a cubic spline through the knots, level at its start."""
    t = np.linspace(0.0, 1.0, len(KNOTS_M))
    start_slope = (KNOTS_M[1, 0] - KNOTS_M[0, 0]) * (len(KNOTS_M) - 1)
    spline = CubicSpline(t, KNOTS_M, bc_type=((1, [start_slope, 0.0]), "not-a-knot"))
    return spline(np.linspace(0.0, 1.0, SAMPLES))


def main() -> None:
    """Write ``route_demo.csv`` next to this script."""
    points = route_demo()
    rows = "\n".join(f"{x:.6f},{y:.6f}" for x, y in points)
    (HERE / "route_demo.csv").write_text("x,y\n" + rows + "\n")


if __name__ == "__main__":
    main()
