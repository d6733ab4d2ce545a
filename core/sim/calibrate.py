"""Calibration of f_deform: the simulated cable's midspan sag between two clamped holds.

The paper measured f_deform(kappa, d) with the cable held at both ends by the robots. Here a
piece of the cable is clamped at each end as a gripper would hold it, left to settle under
gravity, and its midspan sag is compared with the clamped-clamped Euler-Bernoulli beam,
q d^4 / (384 EI).

How it is held, and why:

- Two pinned (or equality-held) vertices per end clamp the rod at the middle of the end edge,
  so the piece is the span plus one vertex spacing long and its end-edge midpoints are ``span``
  apart.
- Holding both ends at a fixed distance would measure how much the edges stretch (the string
  effect) rather than bending, so the right end rides on a slider free to move along the
  cable's axis, without pre-stretch, as two grippers holding a cable do.
- The settling run uses Rayleigh damping chosen to damp the first bending mode critically; the
  damping changes how fast the cable settles, not where.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from core import validate
from core.atomic import write_atomic
from core.errors import ParameterError, SimulationError
from core.planning.params import GRAVITY_M_S2
from core.sim.cable import CableParams, add_cable, configure_cable_options

DEFAULT_SPANS_M: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4)
# First natural frequency of a clamped-clamped beam: omega_1 = BETA1^2 sqrt(EI / (mu L^4)).
_CLAMPED_MODE1 = 22.373
# Fewer elements bias the clamped sag low by about 1.2 / n (7 % at 16, 10 % at 12).
_MIN_SEGMENTS = 12
_SUPPORT_HEIGHT_M = 0.5


@dataclass(frozen=True)
class SagRow:
    """One calibration span.

    Attributes:
        span_m: Distance between the two clamps in [m].
        sag_m: Simulated midspan sag below the clamps in [m].
        beam_theory_m: Clamped-clamped Euler-Bernoulli sag q d^4 / (384 EI) in [m].
    """

    span_m: float
    sag_m: float
    beam_theory_m: float


@dataclass(frozen=True)
class SagCalibration:
    """Measured sag per span for one cable; serialises to the planner's ``--sag-table`` JSON."""

    cable: CableParams
    rows: tuple[SagRow, ...]

    def to_dict(self) -> dict:
        """The JSON document: cable properties and one entry per span (SI units)."""
        return {
            "cable": {
                "linear_density": self.cable.linear_density_kg_m,
                "bending_stiffness": self.cable.bending_stiffness_Nm2,
                "radius": self.cable.radius_m,
                "young": self.cable.young_Pa,
            },
            "spans": [
                {"span": r.span_m, "sag": r.sag_m, "beam_theory": r.beam_theory_m}
                for r in self.rows
            ],
        }

    def write_json(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dict` to ``path`` atomically and return the path."""
        return write_atomic(path, json.dumps(self.to_dict(), indent=2) + "\n")


def beam_sag_m(cable: CableParams, span_m: float) -> float:
    """Clamped-clamped Euler-Bernoulli midspan sag q d^4 / (384 EI) in [m] for span ``span_m``."""
    q_N_m = cable.linear_density_kg_m * GRAVITY_M_S2
    return q_N_m * span_m**4 / (384.0 * cable.bending_stiffness_Nm2)


def calibrate_sag(
    cable: CableParams, spans_m: Sequence[float] = DEFAULT_SPANS_M, *, timestep_s: float = 2.5e-4
) -> SagCalibration:
    """Simulate the clamped cable at each span and measure its settled midspan sag.

    Args:
        cable: The cable's material and section. Each span gets its own piece, discretised like
            the cable (elements no longer than ``cable.segment_length_m``) but with at least 12
            elements, each longer than 1.25 diameters.
        spans_m: Clamp distances in [m], each > 0; duplicates are kept in order.
        timestep_s: Simulation step in [s].

    Returns:
        One row per span, in the given order.

    Raises:
        ParameterError: A span is not positive, or too short for 8 elements longer than the
            cable's diameter.
        SimulationError: The cable diverged or did not settle.
    """
    if len(spans_m) == 0:
        raise ParameterError("calibrate_sag needs at least one span")
    spans = [validate.positive("span", span) for span in spans_m]
    rows = []
    for span in spans:
        sag = simulate_sag_m(cable, span, timestep_s=timestep_s)
        rows.append(SagRow(span_m=span, sag_m=sag, beam_theory_m=beam_sag_m(cable, span)))
    return SagCalibration(cable=cable, rows=tuple(rows))


def simulate_sag_m(
    cable: CableParams,
    span_m: float,
    *,
    timestep_s: float = 2.5e-4,
    settle_speed_m_s: float = 1e-5,
    max_time_s: float = 30.0,
) -> float:
    """Settled midspan sag in [m] of ``cable`` clamped at two holds ``span_m`` apart.

    The left end is clamped to the world, the right end to a slider moving freely along the
    cable's axis (see the module docstring).
    """
    span_m = validate.positive("span_m", span_m)
    n = _segments_for(cable, span_m)
    spacing = span_m / (n - 1)
    piece = cable.replace(length_m=span_m + spacing, n_segments=n)

    spec = mujoco.MjSpec()
    configure_cable_options(spec, timestep_s)
    spec.option.gravity = [0.0, 0.0, -GRAVITY_M_S2]
    x = np.linspace(-spacing / 2.0, span_m + spacing / 2.0, n + 1)
    points = np.stack([x, np.zeros_like(x), np.full_like(x, _SUPPORT_HEIGHT_M)], axis=1)
    omega1 = _CLAMPED_MODE1 * math.sqrt(
        cable.bending_stiffness_Nm2 / (cable.linear_density_kg_m * span_m**4)
    )
    settling = piece.replace(damping_s=2.0 / omega1)
    handle = add_cable(spec, settling, points, name="piece", pinned=(0, 1))
    _add_slider_hold(spec, points[n - 1], (n - 1, n), mass_kg=piece.mass_kg, omega1_rad_s=omega1,
                     timestep_s=timestep_s)
    model = spec.compile()
    data = mujoco.MjData(model)
    handle.place(model, data)

    steps_per_check = max(1, round(0.05 / timestep_s))
    while data.time < max_time_s:
        for _ in range(steps_per_check):
            mujoco.mj_step(model, data)
        if not np.isfinite(data.qpos).all():
            raise SimulationError(f"sag calibration diverged at t={data.time:.3f} s, span {span_m}")
        if np.abs(data.qvel).max() < settle_speed_m_s:
            vertices = handle.vertex_positions(model, data)
            return _midspan_sag_m(vertices, span_m)
    raise SimulationError(
        f"sag calibration at span {span_m} m did not settle within {max_time_s} s "
        f"(max speed {np.abs(data.qvel).max():.2e} m/s)"
    )


def _add_slider_hold(spec: mujoco.MjSpec, at: np.ndarray, vertices: tuple[int, int],
                     *, mass_kg: float, omega1_rad_s: float, timestep_s: float) -> None:
    """The right-hand hold: a slider free along x at ``at`` (3,) [m], welded to two vertices.

    It carries the piece's mass and is damped near critically for the first bending mode
    (``omega1_rad_s``), so the hold clamps the end's slope without taking up axial tension.
    """
    slider = spec.worldbody.add_body(name="slider", pos=np.asarray(at).tolist())
    slider.add_joint(
        name="slider_x",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[1.0, 0.0, 0.0],
        damping=[4.0 * mass_kg * omega1_rad_s, 0.0, 0.0],
    )
    slider.mass = mass_kg
    slider.inertia = [1e-6, 1e-6, 1e-6]
    slider.explicitinertial = True
    for vertex in vertices:
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_CONNECT,
            name1=f"piece/rod_{vertex}",
            name2="slider",
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            solref=[2.0 * timestep_s, 1.0],
            solimp=[0.99, 0.999, 0.001, 0.5, 2.0],
        )


def _segments_for(cable: CableParams, span_m: float) -> int:
    """Even element count (midspan on a vertex) for a calibration piece of span ``span_m``.

    Elements are no longer than the cable's own, at least 12, each >= 1.25 diameters long.
    """
    # With n elements the piece is span + span / (n - 1) long, each element span / (n - 1).
    wanted = max(_MIN_SEGMENTS, math.ceil(span_m / cable.segment_length_m) + 1)
    longest_allowed = math.floor(span_m / (1.25 * cable.diameter_m)) + 1
    n = min(wanted + wanted % 2, longest_allowed - longest_allowed % 2)
    if n < _MIN_SEGMENTS:
        shortest = (_MIN_SEGMENTS - 1) * 1.25 * cable.diameter_m
        raise ParameterError(
            f"span {span_m:g} m is too short to calibrate a {cable.diameter_m:g} m thick cable "
            f"with {_MIN_SEGMENTS} elements longer than its diameter; use spans >= {shortest:g} m"
        )
    return n


def _midspan_sag_m(vertices: np.ndarray, span_m: float) -> float:
    """Drop of the centre line at x = span / 2 below the clamp height, linearly interpolated."""
    z_mid = float(np.interp(span_m / 2.0, vertices[:, 0], vertices[:, 2]))
    return _SUPPORT_HEIGHT_M - z_mid
