"""``clipwright calibrate``: the simulated cable's sag per span, the planner's f_deform table."""

from __future__ import annotations

import argparse
from pathlib import Path

from core.sim.cable import CableParams
from core.sim.calibrate import DEFAULT_SPANS_M, calibrate_sag

NAME = "calibrate"
HELP = "Measure the simulated cable's midspan sag between two clamps (JSON for plan --sag-table)."

_DEFAULTS = CableParams()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the calibration options (SI units; defaults for a 4 mm USB cable)."""
    d = _DEFAULTS
    parser.add_argument("--spans", type=float, nargs="+", default=list(DEFAULT_SPANS_M),
                        help=f"clamp distances in m {list(DEFAULT_SPANS_M)}")
    parser.add_argument("--out", type=Path, default=Path("sag.json"),
                        help="write the calibration JSON here [sag.json]")
    parser.add_argument("--radius", type=float, default=d.radius_m,
                        help=f"cable radius in m [{d.radius_m}]")
    parser.add_argument("--linear-density", type=float, default=d.linear_density_kg_m,
                        help=f"cable mass per length in kg/m [{d.linear_density_kg_m}]")
    parser.add_argument("--young", type=float, default=d.young_Pa,
                        help=f"Young's modulus in Pa, EI = E pi r^4 / 4 [{d.young_Pa:.6g}]")


def run(args: argparse.Namespace) -> int:
    """Calibrate every span, print the table, then write the JSON."""
    cable = _DEFAULTS.replace(
        radius_m=args.radius, linear_density_kg_m=args.linear_density, young_Pa=args.young
    )
    calibration = calibrate_sag(cable, args.spans)
    print(f"EI = {cable.bending_stiffness_Nm2:.4g} N m^2, q = "
          f"{cable.linear_density_kg_m:.4g} kg/m, r = {cable.radius_m:g} m")
    print(f"{'span [m]':>9} {'sag [m]':>11} {'beam [m]':>11} {'sag/beam':>9}")
    for row in calibration.rows:
        print(f"{row.span_m:9.3f} {row.sag_m:11.4e} {row.beam_theory_m:11.4e} "
              f"{row.sag_m / row.beam_theory_m:9.3f}")
    path = calibration.write_json(args.out)
    print(f"wrote {path}")
    return 0
