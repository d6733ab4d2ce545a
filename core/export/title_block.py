"""The drawing's title block: what a line engineer checks before building the board."""

from __future__ import annotations

from core.export.job import ExportJob, cable_type

#: Planner options shown in the title block, with their units.
_PARAMS: tuple[tuple[str, str, str], ...] = (
    ("step", "step", "m"), ("window", "window", ""), ("passes", "passes", ""),
    ("gripper", "l_g", "m"), ("sag_limit", "J_d", "m"),
    ("cost_threshold", "J_s*", "m²"),
)


def planner_method(job: ExportJob) -> str:
    """The placement method's name as the layout records it."""
    method = getattr(job.layout.params, "method", None)
    return f"{method} placement" if method else "Alg. 1 (greedy placement)"


def title_lines(job: ExportJob) -> tuple[tuple[str, str], ...]:
    """(label, value) lines, top to bottom."""
    layout, params = job.layout, job.layout.params
    fixtures = sum(not p.is_holder for p in job.placements)
    holders = [p.id for p in job.placements if p.is_holder]
    parts = ", ".join(f"{c.part} ({c.name})" for c in job.clip_types)
    shown = ", ".join(f"{label} {getattr(params, name):g}{f' {unit}' if unit else ''}"
                      for name, label, unit in _PARAMS if hasattr(params, name))
    status = "converged" if layout.converged else "not converged"
    return (
        ("Drawing", f"Clipwright board drawing: {job.name}"),
        ("Date", job.date),
        ("Scale", "1:1, mm; origin = board's lower-left corner"),
        ("Board", f"{job.board_size_m[0] * 1e3:.0f} x {job.board_size_m[1] * 1e3:.0f} mm"),
        ("Cable", cable_type(job.cable)),
        ("Cut length", f"{job.cut_length_m * 1e3:.0f} mm (shape {layout.length * 1e3:.0f} mm "
                       f"+ head and tail)"),
        ("Clips", f"{fixtures} clips + {len(holders)} holders ({', '.join(holders)}): {parts}"),
        ("J_s", f"{layout.shape_cost:.3g} m² ({status})"),
        ("Planner", f"{planner_method(job)}: {shown}"),
        ("Symbol", "cross = mount point, arrow = opening u, dash = cable held"),
    )
