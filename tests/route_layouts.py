"""Layouts shared by the routing simulation tests (pytest puts tests/ on sys.path)."""

from __future__ import annotations

import dataclasses

from core.planning.layout import Layout
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.shape.curve import arc_length
from core.shape.loaders import load_shape


def one_fixture_layout() -> Layout:
    """The routing demo's first fixture and 10 cm of shape past it: a short route to simulate."""
    layout = plan_fixtures(load_shape("assets/shapes/route_demo.csv", scale=1.0),
                           PlanParams(gripper=0.13))
    arc = arc_length(layout.points)
    keep = arc <= layout.fixtures[0].arc_length + 0.1
    return dataclasses.replace(layout, points=layout.points[keep], length=float(arc[keep][-1]),
                               fixtures=layout.fixtures[:1])
