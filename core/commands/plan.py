"""``clipwright plan``: desired shape -> fixture layout JSON (and the paper's placement figure).

Only argparse-level modules are imported at top level (see :mod:`core.cli`); the planner, the
shape loaders and matplotlib load inside :func:`run`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from core.planning.params import (
    BOUNDS,
    COUNT_ON_ROD_HALVINGS,
    HOLDER_RANGE_M,
    METHODS,
    SPAN_MODELS,
    PlanParams,
    check_shape_bounds,
)

if TYPE_CHECKING:
    import numpy as np

NAME = "plan"
HELP = "Plan clip fixtures for a desired cable shape (CSV, JSON, SVG, DXF or image)."

_DEFAULTS = PlanParams()


def _option(parser: argparse.ArgumentParser, flag: str, field: str, kind: type,
            meaning: str, *, defaults: PlanParams = _DEFAULTS) -> None:
    """One bounded planner option; its help states the default and the valid range."""
    default = getattr(defaults, field)
    parser.add_argument(flag, type=kind, default=default,
                        help=f"{meaning} [{default}; {BOUNDS[field].text()}]")


def add_arguments(parser: argparse.ArgumentParser,
                  out_help: str = "write the layout JSON here",
                  defaults: PlanParams = _DEFAULTS, span_model: bool = True) -> None:
    """Register the plan options (SI units; defaults for a 1 m USB cable).

    Args:
        parser: The subcommand's parser.
        out_help: What ``--out`` writes (commands built on ``plan`` write other documents).
        defaults: The planner defaults that the options and their help state (``route``
            plans with a larger gripper size).
        span_model: Whether ``--span-model``, ``--end-holder``, ``--start-on-rod`` and
            ``--count-on-rod``, ``--count-search`` are options (``route`` sets them by its
            ``beam_spans``, ``end_on_rod``, ``start_on_rod``, ``count_on_rod`` and
            ``count_search`` switches instead).
    """
    parser.add_argument("shape", type=Path,
                        help="desired shape: .csv .json .svg .png .jpg .dxf")
    parser.add_argument("--layer", help="DXF layer of the path [CABLE when it has one, else "
                                        "the first open polyline or spline]")
    parser.add_argument("--clip", metavar="PART",
                        help="clip part from assets/clips/catalogue.json for every fixture [the "
                             "first that takes --cable-diameter]")
    parser.add_argument("--cable-diameter", type=float, default=None,
                        help="cable diameter in m, for the clip's choice [0.004, the simulated "
                             "cable]")
    parser.add_argument("--out", type=Path, help=out_help)
    parser.add_argument("--plot", type=Path, help="write the layout and ROC figure (PNG) here")
    parser.add_argument("--method", choices=METHODS, default=_DEFAULTS.method,
                        help="support placement: optimal (dynamic programming) or greedy (the "
                             f"paper's Algorithm 1) [{_DEFAULTS.method}]")
    if span_model:
        parser.add_argument("--span-model", choices=SPAN_MODELS, default=_DEFAULTS.span_model,
                            help="shape cost between supports: chord (the paper's taut "
                                 "segments), beam (an elastic rod through pin supports; the "
                                 "supports are moved along the shape for it) or beam_held "
                                 "(that rod held along the shape at its start) "
                                 f"[{_DEFAULTS.span_model}]")
        parser.add_argument("--end-holder", action="store_true",
                            help="plan an assistive holder AE at the shape's end: on a beam "
                                 f"span model it is placed up to {HOLDER_RANGE_M * 100:g} cm "
                                 "before the end where the rod, run on straight past it, lies "
                                 "closest to the shape [off]")
        parser.add_argument("--start-on-rod", action="store_true",
                            help="plan the start's assistive holder A0 the same way on the "
                                 f"beam span model: up to {HOLDER_RANGE_M * 100:g} cm past the "
                                 "start, the lead-in straight through it [off]")
        parser.add_argument("--count-on-rod", action="store_true",
                            help="on a beam span model, add shape-error fixtures until the "
                                 "rod (not the chords) meets J_s*: the chord placement is "
                                 f"repeated at half the threshold, at most "
                                 f"{COUNT_ON_ROD_HALVINGS} times [off]")
        parser.add_argument("--count-search", action="store_true",
                            help="on a beam span model, where the rod still misses J_s*, "
                                 "compare every fixture count on the rod and keep the fewest "
                                 "that meets it (none meets: the layout stays) [off]")
    parser.add_argument("--scale", type=float, default=None,
                        help="metres per pixel (images), per SVG user unit or per unit of a DXF "
                             "without $INSUNITS; for an SVG with absolute width/height units "
                             "it overrides them "
                             f"[{_DEFAULTS.scale}; {BOUNDS['scale'].text()}]")
    _option(parser, "--step", "step", float, "arc-length resampling step in m")
    _option(parser, "--window", "window", int, "moving-average window in samples")
    _option(parser, "--passes", "passes", int, "moving-average passes")
    _option(parser, "--gripper", "gripper", float, "gripper size l_g: minimum fixture spacing, m",
            defaults=defaults)
    _option(parser, "--sag-limit", "sag_limit", float, "maximum sag between supports J_d in m")
    _option(parser, "--linear-density", "linear_density", float, "cable mass per length, kg/m")
    _option(parser, "--bending-stiffness", "bending_stiffness", float,
            "cable bending stiffness EI, N m^2")
    parser.add_argument("--sag-table", type=Path,
                        help="measured span-to-sag table (CSV span,sag or calibrate JSON)")
    _option(parser, "--cost-threshold", "cost_threshold", float,
            "shape cost J_s* at which extra fixtures stop, m^2")


def params_from_args(args: argparse.Namespace) -> PlanParams:
    """Validated planner parameters from parsed options (raises ParameterError)."""
    from core.planning.sag import load_sag_table  # noqa: PLC0415  (keeps the parser light)

    return PlanParams(
        step=args.step,
        window=args.window,
        passes=args.passes,
        gripper=args.gripper,
        sag_limit=args.sag_limit,
        linear_density=args.linear_density,
        bending_stiffness=args.bending_stiffness,
        cost_threshold=args.cost_threshold,
        sag_table=load_sag_table(args.sag_table) if args.sag_table else None,
        scale=_DEFAULTS.scale if args.scale is None else args.scale,
        method=args.method,
        span_model=getattr(args, "span_model", _DEFAULTS.span_model),
        end_holder=getattr(args, "end_holder", _DEFAULTS.end_holder),
        start_on_rod=getattr(args, "start_on_rod", _DEFAULTS.start_on_rod),
        count_on_rod=getattr(args, "count_on_rod", _DEFAULTS.count_on_rod),
        count_search=getattr(args, "count_search", _DEFAULTS.count_search),
    )


def load_planned_shape(args: argparse.Namespace, params: PlanParams) -> np.ndarray:
    """The shape of ``args.shape`` in [m]: ``--scale`` given explicitly overrides SVG units.

    The planner's bounds (coordinates, extent, samples at ``params.step``) are checked as soon
    as the points are read, before the shape checks whose work grows with them.
    """
    from core.shape.loaders import load_shape  # noqa: PLC0415

    def bounds(points: np.ndarray, source: str) -> None:
        check_shape_bounds(points, params.step, source)

    return load_shape(args.shape, scale=params.scale, scale_override=args.scale is not None,
                      layer=getattr(args, "layer", None), check=bounds)


def clip_from_args(args: argparse.Namespace):
    """The catalogue's clip type for ``--clip`` / ``--cable-diameter`` (raises InputError)."""
    from core.clips.catalogue import load_catalogue  # noqa: PLC0415
    from core.clips.choice import DEFAULT_CABLE_DIAMETER_M, choose_clip  # noqa: PLC0415

    diameter = DEFAULT_CABLE_DIAMETER_M if args.cable_diameter is None else args.cable_diameter
    # The layout records only the part number, so the simulator (MuJoCo) is not loaded to
    # check the catalogue's sizes against the simulated clip; commands that simulate do.
    return choose_clip(load_catalogue(check_simulated=False), diameter, args.clip)


def run(args: argparse.Namespace) -> int:
    """Plan, then write the outputs only once everything has succeeded."""
    from core.atomic import write_atomic  # noqa: PLC0415  (heavy modules load only to run)
    from core.clips.choice import with_clip  # noqa: PLC0415
    from core.planning.planner import plan_fixtures  # noqa: PLC0415

    params = params_from_args(args)
    clip = clip_from_args(args)
    points = load_planned_shape(args, params)
    layout = with_clip(plan_fixtures(points, params), clip.part)
    png = None
    if args.plot:
        from core.planning.plot import render_layout_png  # noqa: PLC0415  (matplotlib)

        png = render_layout_png(layout)
    if args.out:
        layout.save(args.out)
    if png is not None:
        write_atomic(args.plot, png)
    reasons = ", ".join(f"{f.id} {f.reason}" for f in layout.fixtures) or "none"
    status = "converged" if layout.converged else "not converged"
    print(f"{args.shape}: {layout.length:.3f} m, {len(layout.fixtures)} fixtures ({reasons}); "
          f"J_s = {layout.shape_cost:.3g} m^2 ({status}); longest span {layout.max_span:.3f} m; "
          f"method {params.method}, {params.span_model} spans; clip {clip.part}; "
          f"planned in {layout.plan_s * 1e3:.1f} ms")
    if layout.start_holder is not None:
        print(f"start holder {layout.start_holder.id} at {layout.start_holder.arc_length:.3f} m "
              "along the shape")
    if layout.end_holder is not None:
        end = layout.end_holder
        print(f"end holder {end.id} at {end.arc_length:.3f} m along the shape "
              f"({(layout.length - end.arc_length) * 1e3:.0f} mm before its end)")
    for warning in layout.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    return 0
