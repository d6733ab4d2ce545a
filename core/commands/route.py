"""``clipwright route``: desired shape -> planned fixtures -> the cable routed through them.

Only argparse-level modules are imported at top level (see :mod:`core.cli`): the planner, the
cell and the router load when the command runs, so ``clipwright route --help`` is instant.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from core.commands import plan
from core.errors import ParameterError
from core.planning.params import PlanParams
from core.tasks.route_features import MAX_ATTEMPTS, RouteFeatures

if TYPE_CHECKING:
    from core.planning.layout import Layout
    from core.tasks.route_params import RouteParams

NAME = "route"
#: Default l_g of ``route``: the follower's and leader's wrists must fit between fixtures, [m].
ROUTE_GRIPPER_M = 0.13
HELP = "Plan fixtures for a shape and route the cable through them on the simulated cell."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The plan options plus the run's outputs."""
    # Both wrists work between two neighbouring fixtures: they need more room than one gripper.
    plan.add_arguments(parser, out_help="write the run's JSON report here (default: stdout)",
                       defaults=PlanParams(gripper=ROUTE_GRIPPER_M), span_model=False)
    parser.add_argument("--record", type=Path, help="write the run (npz, >= 30 Hz) here")
    parser.add_argument("--rerun", type=Path, metavar="RUN.rrd",
                        help="also write the run for the Rerun viewer (extra clipwright[rerun])")
    parser.add_argument("--attempts", type=int, default=MAX_ATTEMPTS,
                        help=f"attempts per fixture before it is reported failed [{MAX_ATTEMPTS}]")
    parser.add_argument("--no-perception", action="store_true",
                        help="take S_t from the simulator instead of the overhead camera "
                             "(the JSON then counts oracle_reads)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of every random choice, OMPL's sampling included [0]")
    parser.add_argument("--paper", action="store_true",
                        help="the paper's configuration: every addition beyond it off")
    parser.add_argument("--without", action="append", default=[], metavar="NAME",
                        choices=RouteFeatures.names(),
                        help="turn one addition beyond the paper off (repeatable): "
                             + ", ".join(RouteFeatures.names()))
    parser.add_argument("--with", dest="with_", action="append", default=[], metavar="NAME",
                        choices=RouteFeatures.names(),
                        help="turn one addition on (repeatable; off by default: "
                             + ", ".join(n for n in RouteFeatures.names()
                                         if n not in RouteFeatures().enabled()) + ")")


def route_params_from_args(args: argparse.Namespace) -> RouteParams:
    """The router's options from the run's flags (attempts, perception, seed, features).

    Raises:
        ParameterError: A negative seed.
    """
    from core.tasks.route_params import RouteParams  # noqa: PLC0415  (imports the cell)

    if args.seed < 0:
        raise ParameterError(f"--seed must be an integer >= 0, got {args.seed}")
    return RouteParams(max_attempts=args.attempts, use_perception=not args.no_perception,
                       seed=args.seed, features=route_features_from_args(args))


def route_features_from_args(args: argparse.Namespace) -> RouteFeatures:
    """The additions switched by ``--paper``, ``--with`` and ``--without``."""
    features = RouteFeatures.paper() if args.paper else RouteFeatures()
    return features.with_(*args.with_).without(*args.without)


def route_plan_params(params: PlanParams, features: RouteFeatures) -> PlanParams:
    """The planner options a route plans with: ``params`` on the span model the features pick.

    ``beam_spans`` plans on the rod through pins, held at its start with ``start_holder``;
    ``end_on_rod`` (with ``end_fixture``) plans the end holder ``AE`` on that rod,
    ``start_on_rod`` the start's ``A0`` (not with ``start_holder``, which holds it in place),
    ``count_on_rod`` adds fixtures until the rod meets J_s*, and ``count_search`` compares
    every fixture count on the rod where it still misses it.
    """
    if not features.beam_spans:
        return params.replace(span_model="chord")
    return params.replace(span_model="beam_held" if features.start_holder else "beam",
                          end_holder=features.end_on_rod and features.end_fixture,
                          start_on_rod=features.start_on_rod and not features.start_holder,
                          count_on_rod=features.count_on_rod,
                          count_search=features.count_search)


def layout_from_args(args: argparse.Namespace) -> Layout:
    """The layout to route, planned exactly as ``clipwright plan`` would with the same flags.

    The shape is read with plan's rules (an explicit ``--scale`` overrides SVG units,
    ``--layer`` picks the DXF path, bounds checked before the work), and every fixture records
    the catalogue's clip for ``--clip`` / ``--cable-diameter``, which the cell then builds.
    The span model is the beam's unless ``beam_spans`` is off (``--paper``, ``--without``).
    """
    from core.clips.choice import with_clip  # noqa: PLC0415  (heavy modules load only to run)
    from core.planning.planner import plan_fixtures  # noqa: PLC0415

    params = route_plan_params(plan.params_from_args(args), route_features_from_args(args))
    clip = plan.clip_from_args(args)
    return with_clip(plan_fixtures(plan.load_planned_shape(args, params), params), clip.part)


def run(args: argparse.Namespace) -> int:
    """Plan, route with a progress bar on stderr, then write the JSON and the recording."""
    from tqdm import tqdm  # noqa: PLC0415  (heavy modules load only to run)

    from core.atomic import write_atomic  # noqa: PLC0415
    from core.tasks.routing import Router  # noqa: PLC0415  (the cell, the planners)

    layout = layout_from_args(args)
    route_params = route_params_from_args(args)
    with tqdm(total=len(layout.fixtures), unit="fixture", file=sys.stderr,
              desc=f"route {args.shape.name}") as bar:
        record = args.record is not None or args.rerun is not None
        router = Router(layout, route_params, progress=bar, record=record)
        bar.total = len(router.route_fixtures)  # with the end fixture, if the router adds it
        bar.refresh()
        result = router.run()
    document = json.dumps(result.to_dict(), indent=1)
    if args.out:
        write_atomic(args.out, document)
    else:
        print(document)
    if args.record and result.recording is not None:
        result.recording.save(args.record)  # stiffness_leader/_follower: K_c(t) per sample
    if args.rerun and result.recording is not None:
        from core.recording.rerun_writer import write_rrd  # noqa: PLC0415  (optional extra)

        write_rrd(result.recording, args.rerun)
    if args.plot:
        from core.planning.plot import render_layout_png  # noqa: PLC0415  (matplotlib)

        write_atomic(args.plot, render_layout_png(layout, routed_xy=result.cable_xy))
    clipped = sum(result.clipped)
    error = result.shape_error
    print(f"{args.shape}: {clipped}/{result.fixtures} fixtures clipped, shape error mean "
          f"{error.mean_m * 1000:.1f} mm max {error.max_m * 1000:.1f} mm, "
          f"{result.sim_time_s:.1f} s simulated in {result.wall_time_s:.1f} s "
          f"(RTF {result.real_time_factor:.2f})", file=sys.stderr)
    return 0 if result.success else 1
