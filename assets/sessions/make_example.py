"""Regenerate ``example.json``, the session ``make run`` opens: the bundled drawn stroke, planned.

Usage: python assets/sessions/make_example.py
"""

from __future__ import annotations

from pathlib import Path

from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.loaders import load_shape
from workbench.session_store import Session
from workbench.shape_edit import control_points_from_curve, spline_through

HERE = Path(__file__).resolve().parent
SHAPE = HERE.parent / "shapes" / "drawn_stroke.png"


def example_session() -> Session:
    """The example session: drawn stroke at 1 mm/px, default planner parameters.

    As when a user picks the example in the Shape panel: control points along the traced
    stroke, and the layout planned on the spline through them.
    """
    params = PlanParams(scale=0.001)
    control = control_points_from_curve(load_shape(SHAPE, scale=params.scale))
    return Session(
        shape=control,
        shape_source=f"example:{SHAPE.name}",
        params=params,
        layout=plan_fixtures(spline_through(control), params),
    )


if __name__ == "__main__":
    import json

    from core.atomic import write_atomic

    doc = example_session().to_dict()
    doc["layout"]["timing"]["plan_s"] = 0.0  # keep the file reproducible
    write_atomic(HERE / "example.json", json.dumps(doc, indent=1))
    print(f"wrote {HERE / 'example.json'}")
