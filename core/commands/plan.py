"""``clipwright plan``: desired shape -> fixture layout JSON (and the paper's placement figure)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from core.atomic import write_atomic
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.planning.plot import render_layout_png
from core.planning.sag import load_sag_table
from core.shape.loaders import load_shape

NAME = "plan"
HELP = "Plan clip fixtures for a desired cable shape (CSV, JSON, SVG or image)."

_DEFAULTS = PlanParams()


def add_arguments(parser: argparse.ArgumentParser,
                  out_help: str = "write the layout JSON here") -> None:
    """Register the plan options (SI units; defaults for a 1 m USB cable).

    Args:
        parser: The subcommand's parser.
        out_help: What ``--out`` writes (commands built on ``plan`` write other documents).
    """
    d = _DEFAULTS
    parser.add_argument("shape", type=Path, help="desired shape: .csv .json .svg .png .jpg")
    parser.add_argument("--out", type=Path, help=out_help)
    parser.add_argument("--plot", type=Path, help="write the layout and ROC figure (PNG) here")
    parser.add_argument("--scale", type=float, default=d.scale,
                        help=f"metres per pixel (images) or per user unit (SVG) [{d.scale}]")
    parser.add_argument("--step", type=float, default=d.step,
                        help=f"arc-length resampling step in m [{d.step}]")
    parser.add_argument("--window", type=int, default=d.window,
                        help=f"moving-average window in samples [{d.window}]")
    parser.add_argument("--passes", type=int, default=d.passes,
                        help=f"moving-average passes [{d.passes}]")
    parser.add_argument("--gripper", type=float, default=d.gripper,
                        help=f"gripper size l_g: minimum fixture spacing in m [{d.gripper}]")
    parser.add_argument("--sag-limit", type=float, default=d.sag_limit,
                        help=f"maximum sag between supports J_d in m [{d.sag_limit}]")
    parser.add_argument("--linear-density", type=float, default=d.linear_density,
                        help=f"cable mass per length in kg/m [{d.linear_density}]")
    parser.add_argument("--bending-stiffness", type=float, default=d.bending_stiffness,
                        help=f"cable bending stiffness EI in N m^2 [{d.bending_stiffness}]")
    parser.add_argument("--sag-table", type=Path,
                        help="measured span-to-sag table (CSV span,sag or calibrate JSON)")
    parser.add_argument("--cost-threshold", type=float, default=d.cost_threshold,
                        help=f"shape cost J_s* at which extra fixtures stop, m^2 "
                             f"[{d.cost_threshold}]")


def params_from_args(args: argparse.Namespace) -> PlanParams:
    """Validated planner parameters from parsed options (raises ParameterError)."""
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
        scale=args.scale,
    )


def run(args: argparse.Namespace) -> int:
    """Plan, then write the outputs only once everything has succeeded."""
    params = params_from_args(args)
    layout = plan_fixtures(load_shape(args.shape, scale=params.scale), params)
    png = render_layout_png(layout) if args.plot else None
    if args.out:
        layout.save(args.out)
    if png is not None:
        write_atomic(args.plot, png)
    reasons = ", ".join(f"{f.id} {f.reason}" for f in layout.fixtures) or "none"
    status = "converged" if layout.converged else "not converged"
    print(f"{args.shape}: {layout.length:.3f} m, {len(layout.fixtures)} fixtures ({reasons}); "
          f"J_s = {layout.shape_cost:.3g} m^2 ({status}); longest span {layout.max_span:.3f} m; "
          f"planned in {layout.plan_s * 1e3:.1f} ms")
    for warning in layout.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    return 0
