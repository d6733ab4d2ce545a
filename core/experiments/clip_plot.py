"""Plots of the clip experiment: the paper's Fig. exp_clip_fix (top) and the trials' peak forces."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from core.atomic import write_atomic_with  # noqa: E402
from core.experiments.clip_test import ClipTestResult  # noqa: E402
from core.experiments.trials import TrialsResult  # noqa: E402


def plot_clip_test(result: ClipTestResult, path: str | os.PathLike, F_c_N: float = 5.0) -> Path:
    """The paper's Fig. exp_clip_fix (top): f_u over time for each strategy, as a PNG."""
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    for run in result.runs:
        ax.plot(run.trace.t_s, run.trace.f_u_N, label=run.strategy.replace("_", " "))
    ax.axhline(F_c_N, color="0.5", linestyle="--", linewidth=0.8, label=f"F_c = {F_c_N:g} N")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("f_u on the leader [N]")
    ax.set_title("Contact force along u during clip fixing")
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    try:
        return write_atomic_with(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    finally:
        plt.close(fig)


def plot_trial_peaks(result: TrialsResult, path: str | os.PathLike) -> Path:
    """Histogram of each strategy's peak f_u over the trials, as a PNG."""
    fig, ax = plt.subplots(figsize=(6.0, 3.2))
    peaks = [s.peak_force_N for s in result.stats.values()]
    ax.hist(peaks, bins=15, label=[k.replace("_", " ") for k in result.stats], alpha=0.8)
    ax.set_xlabel("peak f_u on the leader [N]")
    ax.set_ylabel("trials")
    ax.set_title(f"Peak contact force over {len(result.samples)} trials (seed {result.seed})")
    ax.legend()
    fig.tight_layout()
    try:
        return write_atomic_with(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    finally:
        plt.close(fig)
