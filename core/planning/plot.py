"""The paper's Fig. fixture_position in one picture: the layout and its ROC curves."""

from __future__ import annotations

import io

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from core.planning.layout import Layout  # noqa: E402

#: Colour of each fixture reason, shared by the plot and the workbench legend.
REASON_COLOURS = {"curvature": "#1f77b4", "shape_error": "#2ca02c", "sag": "#ff7f0e"}


def render_layout_png(layout: Layout, dpi: int = 120,
                      routed_xy: np.ndarray | None = None) -> bytes:
    """Render the layout (left) and the raw and smoothed ROC with the extrema (right) as PNG.

    Args:
        layout: The planned layout.
        dpi: Resolution of the figure.
        routed_xy: A routed cable's centre line in the board plane, in [m], drawn over the
            layout (e.g. after ``clipwright route``).  # (V, 2)
    """
    fig, (ax_shape, ax_roc) = plt.subplots(1, 2, figsize=(12, 4.8), dpi=dpi)
    try:
        _draw_shape(ax_shape, layout)
        if routed_xy is not None:
            cable = np.asarray(routed_xy, dtype=float)[:, :2]
            ax_shape.plot(cable[:, 0], cable[:, 1], color="tab:red", lw=1.2, alpha=0.8,
                          label="routed cable")
            ax_shape.legend(fontsize=8, loc="best")
        _draw_roc(ax_roc, layout)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
    finally:
        plt.close(fig)
    return buf.getvalue()


def _draw_shape(ax, layout: Layout) -> None:
    pts = layout.points
    ax.plot(pts[:, 0], pts[:, 1], color="0.2", lw=1.5, label="desired shape $S^*$")
    supports = [pts[0], *(f.position for f in layout.fixtures), pts[-1]]
    xs, ys = zip(*supports, strict=True)
    ax.plot(xs, ys, ls=":", color="tab:blue", lw=1.2, label="taut cable through fixtures")
    arrow = 0.04 * max(float(np.ptp(pts[:, 0])), float(np.ptp(pts[:, 1])), 1e-3)
    for reason, colour in REASON_COLOURS.items():
        chosen = [f for f in layout.fixtures if f.reason == reason]
        if not chosen:
            continue
        ax.scatter([f.position[0] for f in chosen], [f.position[1] for f in chosen], s=60,
                   color=colour, edgecolor="k", zorder=3, label=f"{reason} ({len(chosen)})")
        for f in chosen:
            ax.annotate("", xy=f.position + arrow * f.opening, xytext=f.position,
                        arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5})
            ax.annotate(f.id, f.position, textcoords="offset points", xytext=(6, -12), fontsize=8)
    status = "converged" if layout.converged else "not converged"
    ax.set_title(f"{len(layout.fixtures)} fixtures, $J_s$ = {layout.shape_cost:.2e} m$^2$ "
                 f"({status}), longest span {layout.max_span:.3f} m", fontsize=10)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def _draw_roc(ax, layout: Layout) -> None:
    c = layout.curvature
    ax.plot(c.arc_length, np.abs(c.raw), color="0.7", lw=0.8, label="raw ROC $|r_i|$")
    ax.plot(c.arc_length, np.abs(c.smoothed), color="tab:blue", lw=1.5,
            label="smoothed ROC $|r(v)|$")
    if c.extrema:
        idx = list(c.extrema)
        ax.scatter(c.arc_length[idx], np.abs(c.smoothed[idx]), marker="v", color="tab:red",
                   zorder=3, label="bend apexes (extrema)")
    for f in layout.fixtures:
        ax.axvline(f.arc_length, color=REASON_COLOURS[f.reason], lw=0.8, alpha=0.6)
    ax.set_yscale("log")
    ax.set_xlabel("arc length s [m]")
    ax.set_ylabel("radius of curvature [m] (capped where straight)")
    ax.set_title(f"ROC, window {layout.params.window}, {layout.params.passes} passes; "
                 "lines: fixtures", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="best")
