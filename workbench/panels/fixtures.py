"""The Fixtures panel: planner sliders, the ROC plot with its extrema, J_s and warnings.

Each slider (and the number box viser draws beside it) works in the panel's unit (mm, g/m,
mN m^2, cm^2). Its range is the planner's own bound (:data:`core.planning.params.BOUNDS`) in that
unit, so the panel cannot disagree with the planner. A value inside it goes to the planner as
typed (``typed / unit_per_si``, integers rounded); a value outside is clamped to the bound at
once for planning, and the box is set to the clamped value with a note to the tab once the user
has stopped typing for :data:`CLAMP_NOTE_DELAY_S` (a note per keystroke would overwrite the box
while "150" is being typed). The server never echoes a value back to the box it came from
unless it had to change it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import viser
from viser import uplot

from core.planning.layout import Layout
from core.planning.params import BOUNDS, HOLDER_RANGE_M, SPAN_MODELS
from workbench import shape_edit
from workbench.board import board_size_m
from workbench.panels.base import Panel, View
from workbench.state import Change
from workbench.units import panel_units

#: Quiet time after the last keystroke before an out-of-range entry is corrected in the box [s].
CLAMP_NOTE_DELAY_S = 0.8


class SliderSpec(NamedTuple):
    """One planner slider: PlanParams field, label, step and panel units per SI unit."""

    field: str
    label: str
    step: float
    unit_per_si: float

    @property
    def low(self) -> float:
        """The planner's lower bound in the panel's unit."""
        return float(BOUNDS[self.field].lo) * self.unit_per_si

    @property
    def high(self) -> float:
        """The planner's upper bound in the panel's unit."""
        return float(BOUNDS[self.field].hi) * self.unit_per_si

    @property
    def unit(self) -> str:
        """The unit as the label says it (between the brackets), or ''."""
        return self.label[self.label.find("[") + 1 : -1] if "[" in self.label else ""


SLIDERS: tuple[SliderSpec, ...] = (
    SliderSpec("window", "Window [samples]", 1, 1.0),
    SliderSpec("passes", "Passes", 1, 1.0),
    SliderSpec("step", "Step [mm]", 0.01, 1e3),
    SliderSpec("gripper", "Gripper l_g [mm]", 1.0, 1e3),
    SliderSpec("sag_limit", "Sag limit [mm]", 0.01, 1e3),
    SliderSpec("bending_stiffness", "Stiffness EI [mN m²]", 0.001, 1e3),
    SliderSpec("linear_density", "Density [g/m]", 0.1, 1e3),
    SliderSpec("cost_threshold", "Cost threshold J_s* [cm²]", 0.1, 1e4),
)
INTEGER_FIELDS = frozenset({"window", "passes"})


def gui_value(spec: SliderSpec, si_value: float) -> float:
    """A PlanParams value in the slider's unit (rounded off float noise, not clamped)."""
    value = float(si_value) * spec.unit_per_si
    return float(round(value)) if spec.field in INTEGER_FIELDS else float(f"{value:.10g}")


def si_value(spec: SliderSpec, value: float) -> float | int:
    """A slider value as the PlanParams field expects it (exactly the typed value, in SI)."""
    if spec.field in INTEGER_FIELDS:
        return int(round(value))
    return float(value) / spec.unit_per_si


def clamped(spec: SliderSpec, value: float) -> float:
    """``value`` within the planner's bound, in the panel's unit."""
    return float(np.clip(value, spec.low, spec.high))


def layout_summary(layout: Layout, warnings: list[str] | None = None) -> str:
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
    lines += [f"⚠ {panel_units(w)}" for w in (*layout.warnings, *(warnings or []))]
    return "\n\n".join(lines)


def off_board_warning(layout: Layout) -> list[str]:
    """A warning naming the fixtures that lie off the board, if any."""
    size = board_size_m()
    off = [f.id for f in layout.fixtures if shape_edit.outside_board(f.position[None], size)]
    if not off:
        return []
    return [f"**off the board** ({size[0] * 1e3:.0f} × {size[1] * 1e3:.0f} mm): {', '.join(off)}"]


class FixturesPanel(Panel):
    """Sliders write the planner parameters; the loop replans and shows the result here."""

    title = "Fixtures"

    def __init__(self, server: viser.ViserServer, state) -> None:
        self._notes_lock = threading.Lock()
        #: field -> (typed value, clamped value, tab, when): corrections still to show.
        self._notes: dict[str, tuple[float, float, int | None, float]] = {}
        super().__init__(server, state)

    def build(self) -> None:
        """The sliders, the 0.5 l_g checkbox, the span model, the holders, ROC plot, summary."""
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
                hint=f"{spec.low:g} to {spec.high:g} {spec.unit} (the planner's bounds)",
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
                state.set_half_gripper(self.half_gripper.value, event.client_id)

        self.span_model = gui.add_dropdown(
            "Span model", SPAN_MODELS, initial_value=state.params.span_model,
            hint="chord: the paper's taut segments; beam: an elastic rod through the clips, "
                 "the fixtures moved along the shape for it; beam_held: that rod held along "
                 "the shape at its start (a direction-holding start fixture)")

        @self.span_model.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                state.set_params(event.client_id, span_model=self.span_model.value)

        self.end_holder = self._flag(
            "End holder AE", "end_holder",
            "Plan the assistive holder at the shape's end; on a beam span model it is a "
            f"support of the rod, up to {HOLDER_RANGE_M * 100:g} cm before the end where the rod "
            "lies closest")
        self.start_on_rod = self._flag(
            "Start holder A0 on the rod", "start_on_rod",
            "On the beam span model, plan the start's assistive holder as a support of the "
            f"rod: up to {HOLDER_RANGE_M * 100:g} cm past the start, the lead-in straight through "
            "it")
        self.count_on_rod = self._flag(
            "Count fixtures on the rod", "count_on_rod",
            "On a beam span model, add shape-error fixtures until the rod, not the taut "
            "chords, meets the shape cost threshold J_s*")
        self.count_search = self._flag(
            "Compare counts on the rod", "count_search",
            "On a beam span model, where the rod still misses J_s*, compare every fixture "
            "count on the rod and keep the fewest that meets it")

        self.roc = gui.add_uplot(roc_plot_data(None), **roc_plot_options())
        self.summary = gui.add_markdown("No layout yet.")

    def _flag(self, label: str, field: str, hint: str) -> viser.GuiCheckboxHandle:
        """A checkbox for the boolean planner parameter ``field``, set from any tab."""
        initial = getattr(self.state.params, field)
        handle = self.server.gui.add_checkbox(label, initial_value=initial, hint=hint)

        @handle.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is not None:
                self.state.set_params(event.client_id, **{field: handle.value})

        return handle

    def _on_slider(self, spec: SliderSpec, handle: viser.GuiSliderHandle) -> Callable:
        def callback(event: viser.GuiEvent) -> None:
            if event.client is None:
                return
            typed = float(handle.value)
            value = clamped(spec, typed)
            with self._notes_lock:
                if value != typed:
                    self._notes[spec.field] = (typed, value, event.client_id, time.monotonic())
                else:
                    self._notes.pop(spec.field, None)
            self.state.set_params(event.client_id, **{spec.field: si_value(spec, value)})

        return callback

    def sync(self, view: View, changed: Change) -> None:
        """Corrections of out-of-range entries, slider values, ROC plot and summary."""
        self._show_corrections()
        if changed & Change.PARAMS:
            params = view.snapshot.params.to_dict()
            with self._notes_lock:
                pending = set(self._notes)
            for spec in SLIDERS:
                handle = self.sliders[spec.field]
                shown = gui_value(spec, params[spec.field])
                if spec.field not in pending and abs(handle.value - shown) > 1e-9 * max(
                    1.0, abs(shown)
                ):
                    handle.value = shown  # another tab, a loaded session: never the typist's own
            self.half_gripper.value = view.snapshot.half_gripper
            self.span_model.value = view.snapshot.params.span_model
            self.end_holder.value = view.snapshot.params.end_holder
            self.start_on_rod.value = view.snapshot.params.start_on_rod
            self.count_on_rod.value = view.snapshot.params.count_on_rod
            self.count_search.value = view.snapshot.params.count_search
        if not changed & (Change.LAYOUT | Change.FIXTURES):
            return
        layout = view.layout
        if layout is None:
            error = panel_units(view.plan_error) if view.plan_error else ""
            self.summary.content = f"**No layout**: {error}" if error else "No layout yet."
            return
        self.roc.data = roc_plot_data(layout)
        self.summary.content = layout_summary(layout, off_board_warning(layout))

    def _show_corrections(self) -> None:
        now = time.monotonic()
        with self._notes_lock:
            due = {f: n for f, n in self._notes.items() if now - n[3] >= CLAMP_NOTE_DELAY_S}
            for field in due:
                del self._notes[field]
        specs = {spec.field: spec for spec in SLIDERS}
        for field, (typed, value, client_id, _) in due.items():
            spec = specs[field]
            self.sliders[field].value = value
            self.state.notify(
                spec.label.split(" [")[0],
                f"{typed:g} {spec.unit} is outside the planner's range {spec.low:g} to "
                f"{spec.high:g} {spec.unit}; using {value:g} {spec.unit}",
                error=False,
                client_id=client_id,
            )


def roc_plot_options() -> dict:
    """The ROC plot's options: numeric x axis (arc length s [m]), log y axis (|ROC| [m]).

    The x scale is not a time scale (uPlot's default), so no clock labels; the log y axis shows
    both 2 cm bends and the 100 m cap of straight runs.
    """
    return {
        "series": (
            uplot.Series(label="s [m]"),
            uplot.Series(label="raw |ROC| [m]", stroke="#999999", width=1),
            uplot.Series(label="smoothed |ROC| [m]", stroke="#1f77b4", width=2),
            uplot.Series(
                label="extrema",
                stroke="#d62728",
                width=0,
                points=uplot.Series_Points(show=True, size=8, fill="#d62728"),
            ),
        ),
        "title": "Radius of curvature (100 m: straight)",
        "aspect": 1.6,
        "scales": {
            "x": uplot.Scale(time=False, auto=True),
            "y": uplot.Scale(auto=True, distr=3, log=10),
        },
        "axes": (uplot.Axis(label="arc length s [m]"), uplot.Axis(label="|ROC| [m], log")),
    }


def roc_plot_data(layout: Layout | None) -> tuple[np.ndarray, ...]:
    """(arc length, raw |ROC|, smoothed |ROC|, extrema markers) of ``layout``, in [m].

    The markers are NaN (a gap) where there is no extremum. Without a layout, a line at 1 m
    over [0, 1] m, so the plot is never empty.
    """
    if layout is None:
        s = np.array([0.0, 1.0])
        return (s, np.ones(2), np.ones(2), np.full(2, np.nan))
    curv = layout.curvature
    marks = np.full(len(curv.arc_length), np.nan)
    extrema = list(curv.extrema)
    marks[extrema] = np.asarray(curv.smoothed)[extrema]
    return (
        np.asarray(curv.arc_length),
        np.abs(curv.raw),
        np.abs(curv.smoothed),
        np.abs(marks),
    )
