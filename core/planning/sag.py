"""Sag models f_deform(kappa, d): midspan sag of the cable between two supports a distance d apart.

The planner's upper spacing limit (the paper's C(d), eq. fixture_global_constraint) is the
largest span whose sag stays within the limit J_d.
"""

from __future__ import annotations

import abc
import csv
import json
import os
from pathlib import Path

import numpy as np

from core import validate
from core.errors import InputError
from core.planning.params import GRAVITY_M_S2, PlanParams


class SagModel(abc.ABC):
    """Midspan sag as a function of the span between two supports."""

    @abc.abstractmethod
    def sag(self, span_m: np.ndarray | float) -> np.ndarray:
        """Midspan sag in [m] for each span in [m]."""

    @abc.abstractmethod
    def max_span(self, sag_limit_m: float) -> float:
        """The largest span in [m] whose sag does not exceed ``sag_limit_m``."""


class BeamSag(SagModel):
    """Clamped-clamped Euler-Bernoulli beam under its own weight: q d^4 / (384 EI).

    Args:
        linear_density_kg_m: Mass per length in [kg/m]; q = linear_density * g.
        bending_stiffness_Nm2: Bending stiffness EI in [N m^2].
    """

    def __init__(self, linear_density_kg_m: float, bending_stiffness_Nm2: float) -> None:
        self.q_N_m = validate.positive("linear_density", linear_density_kg_m) * GRAVITY_M_S2
        self.ei_Nm2 = validate.positive("bending_stiffness", bending_stiffness_Nm2)

    def sag(self, span_m: np.ndarray | float) -> np.ndarray:
        """Midspan sag in [m]."""
        return self.q_N_m * np.asarray(span_m, dtype=float) ** 4 / (384.0 * self.ei_Nm2)

    def max_span(self, sag_limit_m: float) -> float:
        """Closed-form inverse of :meth:`sag`."""
        return float((384.0 * self.ei_Nm2 * sag_limit_m / self.q_N_m) ** 0.25)


class TableSag(SagModel):
    """A measured span-to-sag table, interpolated monotonically (PCHIP).

    Beyond the last row the sag is extrapolated with the beam law's d^4 growth anchored at that
    row; below the first row it falls to zero the same way. The table must not decrease.

    Args:
        rows: (span [m], sag [m]) pairs, at least two distinct spans.
    """

    def __init__(self, rows: tuple[tuple[float, float], ...]) -> None:
        table = np.array(sorted((float(s), float(d)) for s, d in rows), dtype=float)
        if table.shape[0] < 2 or np.unique(table[:, 0]).size != table.shape[0]:
            raise InputError("sag table needs at least two rows with distinct spans")
        if np.any(np.diff(table[:, 1]) < 0.0):
            raise InputError("sag table must not decrease with span (sag grows with span)")
        self.spans_m = table[:, 0]
        self.sags_m = table[:, 1]
        # Imported here: scipy.interpolate costs ~0.9 s, and only a measured table needs it.
        from scipy.interpolate import PchipInterpolator  # noqa: PLC0415

        self._interp = PchipInterpolator(self.spans_m, self.sags_m, extrapolate=False)

    def sag(self, span_m: np.ndarray | float) -> np.ndarray:
        """Midspan sag in [m], interpolated or extrapolated as described above."""
        d = np.asarray(span_m, dtype=float)
        lo, hi = self.spans_m[0], self.spans_m[-1]
        inside = np.nan_to_num(self._interp(np.clip(d, lo, hi)))
        below = self.sags_m[0] * (d / lo) ** 4
        above = self.sags_m[-1] * (d / hi) ** 4
        return np.where(d < lo, below, np.where(d > hi, above, inside))

    def max_span(self, sag_limit_m: float) -> float:
        """The largest span within the limit, found by bisection on the monotone model."""
        lo, hi = 0.0, float(self.spans_m[-1])
        while float(self.sag(hi)) <= sag_limit_m:
            lo, hi = hi, 2.0 * hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if float(self.sag(mid)) <= sag_limit_m else (lo, mid)
        return lo


def sag_model_for(params: PlanParams) -> SagModel:
    """The sag model the parameters select: the measured table if given, else beam theory."""
    if params.sag_table is not None:
        return TableSag(params.sag_table)
    return BeamSag(params.linear_density, params.bending_stiffness)


def load_sag_table(path: str | os.PathLike) -> tuple[tuple[float, float], ...]:
    """Read a span-to-sag table from CSV (``span,sag`` rows, optional header) or JSON.

    JSON is either the output of ``clipwright calibrate`` (``{"spans": [{"span": .., "sag": ..}]}``)
    or a plain list of ``[span, sag]`` pairs. Values are in [m].
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such sag table file")
    text = p.read_text()
    try:
        if p.suffix.lower() == ".json":
            data = json.loads(text)
            entries = data["spans"] if isinstance(data, dict) else data
            rows = [
                (e["span"], e["sag"]) if isinstance(e, dict) else (e[0], e[1]) for e in entries
            ]
        else:
            rows = [r for r in csv.reader(text.splitlines()) if r and r[0].strip()]
            if rows and not _is_number(rows[0][0]):
                rows = rows[1:]
            rows = [(r[0], r[1]) for r in rows]
        table = tuple((float(s), float(d)) for s, d in rows)
    except (KeyError, IndexError, TypeError, ValueError, json.JSONDecodeError) as exc:
        raise InputError(f"{p}: not a span,sag table ({exc})") from None
    if len(table) < 2:
        raise InputError(f"{p}: a sag table needs at least 2 rows, found {len(table)}")
    if not all(np.isfinite(table).ravel()):
        raise InputError(f"{p}: sag table has non-finite values")
    return table


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
