"""The Fixtures panel: planner sliders, the live ROC plot with its extrema, J_s and warnings."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import viser
from viser import uplot

from core.planning.layout import Layout
from workbench.panels.base import Panel, View


class SliderSpec(NamedTuple):
    """One planner slider: GUI units times ``to_si`` give the PlanParams field in SI units."""

    field: str
    label: str
    low: float
    high: float
    step: float
    to_si: float


SLIDERS: tuple[SliderSpec, ...] = (
    SliderSpec("window", "Window [samples]", 1, 51, 1, 1.0),
    SliderSpec("passes", "Passes", 0, 10, 1, 1.0),
    SliderSpec("step", "Step [mm]", 1.0, 20.0, 0.5, 1e-3),
    SliderSpec("gripper", "Gripper l_g [mm]", 10.0, 200.0, 1.0, 1e-3),
    SliderSpec("sag_limit", "Sag limit [mm]", 0.5, 30.0, 0.5, 1e-3),
    SliderSpec("bending_stiffness", "Stiffness EI [mN m²]", 0.05, 10.0, 0.05, 1e-3),
    SliderSpec("linear_density", "Density [g/m]", 5.0, 200.0, 1.0, 1e-3),
    SliderSpec("cost_threshold", "Cost threshold J_s* [cm²]", 0.0, 200.0, 1.0, 1e-4),
)
INTEGER_FIELDS = frozenset({"window", "passes"})


def gui_value(spec: SliderSpec, si_value: float) -> float:
    """A PlanParams value in the slider's units, clamped to its range."""
    return float(np.clip(si_value / spec.to_si, spec.low, spec.high))


def si_value(spec: SliderSpec, value: float) -> float | int:
    """A slider value as the PlanParams field expects it."""
    return int(round(value)) if spec.field in INTEGER_FIELDS else float(value) * spec.to_si


def layout_summary(layout: Layout) -> str:
    """Markdown: fixture counts by reason, J_s, convergence, longest span, timing, warnings."""
    counts = {
        r: sum(f.reason == r for f in layout.fixtures) for r in ("curvature", "shape_error", "sag")
    }
    lines = [
        f"**{len(layout.fixtures)} fixtures** ({counts['curvature']} curvature, "
        f"{counts['shape_error']} shape error, {counts['sag']} sag)",
        f"J_s = {layout.shape_cost * 1e4:.3f} cm², "
        f"{'converged' if layout.converged else 'NOT converged'}",
        f"longest span {layout.max_span * 1e3:.0f} mm, planned in {layout.plan_s * 1e3:.1f} ms",
    ]
    lines += [f"⚠ {w}" for w in layout.warnings]
    return "\n\n".join(lines)


class FixturesPanel(Panel):
    """Sliders write the planner parameters; the loop replans and shows the result here."""

    title = "Fixtures"

    def build(self) -> None:
        """The sliders, the 0.5 l_g checkbox, the ROC plot and the summary."""
        gui, state = self.server.gui, self.state
        params = state.params.to_dict()
        self.sliders: dict[str, viser.GuiSliderHandle] = {}
        for spec in SLIDERS:
            handle = gui.add_slider(
                spec.label,
                min=spec.low,
                max=spec.high,
                step=spec.step,
                initial_value=gui_value(spec, params[spec.field]),
            )
            handle.on_update(self._on_slider(spec, handle))
            self.sliders[spec.field] = handle
        self.half_gripper = gui.add_checkbox(
            "0.5 l_g (paper's exp.)",
            initial_value=state.half_gripper,
            hint="Plan with half the gripper size, as the paper's placing experiment did",
        )

        @self.half_gripper.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                state.set_half_gripper(self.half_gripper.value)

        empty = np.zeros(2)
        self.roc = gui.add_uplot(
            (np.array([0.0, 1.0]), empty, empty, np.full(2, np.nan)),
            (
                uplot.Series(label="s [m]"),
                uplot.Series(label="raw ROC [m]", stroke="#aaaaaa", width=1),
                uplot.Series(label="smoothed ROC [m]", stroke="#1f77b4", width=2),
                uplot.Series(
                    label="extrema",
                    stroke="#d62728",
                    width=0,
                    points=uplot.Series_Points(show=True, size=8, fill="#d62728"),
                ),
            ),
            title="Radius of curvature",
            aspect=1.6,
            scales={"y": uplot.Scale(auto=True)},
        )
        self.summary = gui.add_markdown("No layout yet.")

    def _on_slider(self, spec: SliderSpec, handle: viser.GuiSliderHandle) -> Callable:
        def callback(event: viser.GuiEvent) -> None:
            if event.client is not None:
                self.state.set_params(event.client_id, **{spec.field: si_value(spec, handle.value)})

        return callback

    def sync(self, view: View, changed: frozenset[str]) -> None:
        """Slider values (other tabs, loaded sessions), ROC plot and summary on a new layout."""
        if "params" in changed:
            params = view.snapshot.params.to_dict()
            for spec in SLIDERS:
                self.sliders[spec.field].value = gui_value(spec, params[spec.field])
            self.half_gripper.value = view.snapshot.half_gripper
        if "layout" not in changed:
            return
        layout = view.layout
        if layout is None:
            self.summary.content = (
                f"**No layout**: {view.plan_error}" if view.plan_error else "No layout yet."
            )
            return
        curv = layout.curvature
        marks = np.full(len(curv.arc_length), np.nan)
        marks[list(curv.extrema)] = curv.smoothed[list(curv.extrema)]
        self.roc.data = (curv.arc_length, curv.raw, curv.smoothed, marks)
        self.summary.content = layout_summary(layout)
