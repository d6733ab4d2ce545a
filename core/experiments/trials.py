"""Robustness trials of the clip experiment: both strategies under random perturbations.

Each trial draws, from its own seed, a pose error of the real clip against the nominal one the
arms and the skill use (a displacement of up to ``clip_error_m`` along x and y and a rotation of
up to ``clip_error_rad``, uniform), a cable bending stiffness scale (log-uniform in
``stiffness_scale``), the cable-clip friction coefficient (uniform in ``friction``; the clip's
contacts govern it) and white noise of ``force_noise_N`` on the force the skill reads. Both
strategies run from the same prepared start of that trial.

Trials run as a sweep (:mod:`core.sweep`): in this process, in local worker processes or on a
Dask cluster, gathered as each finishes, optionally logged to a JSON-lines file and resumed
from it. Trial i always gets the i-th child of ``numpy.random.SeedSequence(seed)``, so the
results depend on the seed only, not on where or in which order the trials ran. A trial that
raises is counted as failed (reported apart from the statistics); the others go on.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core import validate
from core.atomic import write_atomic
from core.errors import ParameterError
from core.experiments.clip_test import ClipTestConfig, run_clip_test
from core.experiments.strategies import STRATEGIES
from core.sweep import SweepRecord, Trial, make_executor, run_sweep


@dataclass(frozen=True)
class TrialRanges:
    """The perturbation ranges of the trials.

    Attributes:
        clip_error_m: Largest clip displacement along x and along y, in [m].
        clip_error_rad: Largest clip rotation about z, in [rad].
        stiffness_scale: Range (low, high) of the cable's bending stiffness factor.
        friction: Range (low, high) of the cable-clip friction coefficient.
        force_noise_N: Standard deviation of the force noise the skill reads, in [N].
    """

    clip_error_m: float = 0.003
    clip_error_rad: float = math.radians(5.0)
    stiffness_scale: tuple[float, float] = (0.5, 2.0)
    friction: tuple[float, float] = (0.2, 0.4)
    force_noise_N: float = 0.5

    def __post_init__(self) -> None:
        validate.non_negative("clip_error_m", self.clip_error_m)
        validate.non_negative("clip_error_rad", self.clip_error_rad)
        validate.non_negative("force_noise_N", self.force_noise_N)
        for name in ("stiffness_scale", "friction"):
            lo, hi = getattr(self, name)
            if not 0.0 < lo <= hi:
                raise ParameterError(f"{name} must be a range 0 < low <= high, got ({lo}, {hi})")


@dataclass(frozen=True)
class TrialSample:
    """One trial's perturbation.

    Attributes:
        index: Trial number.
        clip_error_m: Clip displacement (dx, dy), in [m].
        clip_error_rad: Clip rotation, in [rad].
        stiffness_scale: Factor on the cable's Young's modulus.
        friction: Cable-clip friction coefficient.
        force_noise_N: Force noise sigma, in [N].
        noise_seed: Seed of the force noise.
    """

    index: int
    clip_error_m: tuple[float, float]
    clip_error_rad: float
    stiffness_scale: float
    friction: float
    force_noise_N: float
    noise_seed: int

    def perturbation(self) -> dict:
        """The perturbation as JSON-able values (the trials JSON and the sweep log keep it)."""
        values = dataclasses.asdict(self)
        values["clip_error_m"] = list(self.clip_error_m)
        return values

    @classmethod
    def from_perturbation(cls, values: dict) -> TrialSample:
        """The sample :meth:`perturbation` describes."""
        return cls(**{**values, "clip_error_m": tuple(values["clip_error_m"])})

    def config(self, base: ClipTestConfig) -> ClipTestConfig:
        """``base`` with this trial's perturbation applied."""
        setup = base.setup
        perturbed = dataclasses.replace(
            setup,
            cable=setup.cable.replace(young_Pa=setup.cable.young_Pa * self.stiffness_scale),
            clip=dataclasses.replace(setup.clip, friction=self.friction),
            clip_error_m=self.clip_error_m,
            clip_error_rad=self.clip_error_rad,
        )
        plant = dataclasses.replace(
            base.plant, force_noise_N=self.force_noise_N, seed=self.noise_seed
        )
        return dataclasses.replace(base, setup=perturbed, plant=plant)


def sample_trials(n: int, seed: int, ranges: TrialRanges | None = None) -> tuple[TrialSample, ...]:
    """Draw ``n`` trials; trial i uses the i-th child of ``SeedSequence(seed)``."""
    validate.at_least("n", n, 1)
    r = ranges or TrialRanges()
    samples = []
    for index, child in enumerate(np.random.SeedSequence(seed).spawn(n)):
        rng = np.random.default_rng(child)
        dx, dy = rng.uniform(-r.clip_error_m, r.clip_error_m, size=2)
        lo, hi = r.stiffness_scale
        samples.append(TrialSample(
            index=index,
            clip_error_m=(float(dx), float(dy)),
            clip_error_rad=float(rng.uniform(-r.clip_error_rad, r.clip_error_rad)),
            stiffness_scale=float(math.exp(rng.uniform(math.log(lo), math.log(hi)))),
            friction=float(rng.uniform(*r.friction)),
            force_noise_N=r.force_noise_N,
            noise_seed=int(rng.integers(2**31)),
        ))
    return tuple(samples)


@dataclass(frozen=True)
class TrialOutcome:
    """One strategy in one trial.

    Attributes:
        index: Trial number.
        strategy: The strategy.
        success: The skill succeeded with the cable seated.
        seated: The cable is seated at the end (with ``success`` False and the node
            ``success``: a false success).
        back_wall_contact: The cable touched the back wall.
        peak_force_N: Largest f_u the skill read, in [N].
        peak_wall_force_N: Largest back-wall force on the cable, in [N].
        final_node: The skill's terminal node.
    """

    index: int
    strategy: str
    success: bool
    seated: bool
    back_wall_contact: bool
    peak_force_N: float
    peak_wall_force_N: float
    final_node: str


def run_trial(sample: TrialSample, base: ClipTestConfig | None = None) -> tuple[TrialOutcome, ...]:
    """Both strategies of one trial, from the same prepared start."""
    result = run_clip_test(sample.config(base or ClipTestConfig()))
    return tuple(
        TrialOutcome(sample.index, r.strategy, r.success, r.seated, r.back_wall_contact,
                     r.peak_force_N, r.peak_wall_force_N, r.final_node)
        for r in result.runs
    )


@dataclass(frozen=True)
class StrategyStats:
    """Aggregate of one strategy over the trials.

    Attributes:
        n: Number of trials.
        success_rate: Fraction of successful trials.
        back_wall_hits: Trials whose cable touched the back wall.
        peak_force_N: Each trial's peak f_u, in trial order, in [N].
    """

    n: int
    success_rate: float
    back_wall_hits: int
    peak_force_N: tuple[float, ...]

    def to_dict(self) -> dict:
        """The issue's per-strategy object."""
        return {
            "n": self.n,
            "success_rate": self.success_rate,
            "back_wall_hits": self.back_wall_hits,
            "peak_force": list(self.peak_force_N),
        }

    def peak_quantiles_N(self, q: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)
                         ) -> tuple[float, ...]:
        """Quantiles ``q`` (default min, quartiles, max) of the peak forces, in [N]."""
        return tuple(float(v) for v in np.quantile(self.peak_force_N, q))


@dataclass(frozen=True)
class TrialsResult:
    """All trials: the samples, every outcome, the per-strategy statistics and each record.

    Attributes:
        seed: Seed of the whole set.
        samples: Every trial's perturbation, in trial order.
        outcomes: Both strategies' outcomes of every completed trial.
        stats: Per-strategy statistics over the completed trials.
        records: The sweep's record of each trial (status, error, attempts), in trial order.
    """

    seed: int
    samples: tuple[TrialSample, ...]
    outcomes: tuple[TrialOutcome, ...]
    stats: dict[str, StrategyStats] = field(default_factory=dict)
    records: tuple[SweepRecord, ...] = ()

    @property
    def failed(self) -> tuple[SweepRecord, ...]:
        """The trials that raised or lost their worker too often."""
        return tuple(r for r in self.records if not r.ok)

    def to_dict(self) -> dict:
        """``{"trials": {strategy: {...}}, "seed": S}`` plus each trial's perturbation.

        ``per_trial`` lists, in trial order, ``index``, ``perturbation``, ``status``, ``error``
        and each strategy's outcome; ``failed`` counts the trials without outcomes.
        """
        by_trial: dict[int, dict] = {}
        for o in self.outcomes:
            by_trial.setdefault(o.index, {})[o.strategy] = _outcome_dict(o)
        status = {r.index: r for r in self.records}
        per_trial = [{
            "index": s.index,
            "perturbation": s.perturbation(),
            "status": status[s.index].status if s.index in status else "ok",
            "error": status[s.index].error if s.index in status else None,
            "outcomes": by_trial.get(s.index, {}),
        } for s in self.samples]
        return {"trials": {k: v.to_dict() for k, v in self.stats.items()}, "seed": self.seed,
                "failed": len(self.failed), "per_trial": per_trial}

    def write_json(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dict` as JSON, atomically; returns the path."""
        return write_atomic(path, json.dumps(self.to_dict()) + "\n")


def _outcome_dict(o: TrialOutcome) -> dict:
    return {k: v for k, v in dataclasses.asdict(o).items() if k not in ("index", "strategy")}


def summarize(outcomes: tuple[TrialOutcome, ...]) -> dict[str, StrategyStats]:
    """Per-strategy statistics of ``outcomes`` (in :data:`STRATEGIES` order)."""
    stats = {}
    for strategy in STRATEGIES:
        mine = sorted((o for o in outcomes if o.strategy == strategy), key=lambda o: o.index)
        if not mine:
            continue
        stats[strategy] = StrategyStats(
            n=len(mine),
            success_rate=sum(o.success for o in mine) / len(mine),
            back_wall_hits=sum(o.back_wall_contact for o in mine),
            peak_force_N=tuple(o.peak_force_N for o in mine),
        )
    return stats


def sweep_trials(samples: tuple[TrialSample, ...], seed: int) -> list[Trial]:
    """The sweep's trials: key ``trial-<i>``, the set's seed, the sample's perturbation."""
    return [Trial(s.index, f"trial-{s.index}", seed, s.perturbation()) for s in samples]


def clip_trial(trial: Trial, base: ClipTestConfig | None = None) -> dict:
    """The sweep's trial function: both strategies of one trial, as JSON-able outcomes."""
    sample = TrialSample.from_perturbation(trial.perturbation)
    return {"outcomes": [dataclasses.asdict(o) for o in run_trial(sample, base)]}


def run_trials(
    n: int,
    seed: int,
    jobs: int = 1,
    *,
    cluster: str | None = None,
    log: str | os.PathLike | None = None,
    resume: bool = False,
    ranges: TrialRanges | None = None,
    base: ClipTestConfig | None = None,
    progress: Callable[[TrialOutcome], None] | None = None,
) -> TrialsResult:
    """Run ``n`` trials as a sweep (see the module docstring).

    Args:
        n: Number of trials.
        seed: Seed of the whole set.
        jobs: Local worker processes (1: this process), or the workers of ``cluster="local"``.
        cluster: A Dask scheduler address (``tcp://HOST:8786``) or ``local``; None: local.
        log: JSON-lines file each trial's record is appended to as it finishes.
        resume: Skip the trials ``log`` already holds.
        ranges: Perturbation ranges.
        base: The unperturbed configuration.
        progress: Called with each outcome as it arrives.
    """
    samples = sample_trials(n, seed, ranges)
    fn = clip_trial if base is None else functools.partial(clip_trial, base=base)

    def arrived(record: SweepRecord) -> None:
        if progress is not None and record.ok:
            for outcome in _outcomes(record):
                progress(outcome)

    with make_executor(jobs, cluster) as executor:
        records = run_sweep(fn, sweep_trials(samples, seed), executor, log=log, resume=resume,
                            progress=f"clip trials ({executor.description})",
                            on_record=arrived)
    outcomes = tuple(o for r in records if r.ok for o in _outcomes(r))
    ordered = tuple(sorted(outcomes, key=lambda o: (o.index, STRATEGIES.index(o.strategy))))
    return TrialsResult(seed=seed, samples=samples, outcomes=ordered, stats=summarize(ordered),
                        records=records)


def _outcomes(record: SweepRecord) -> tuple[TrialOutcome, ...]:
    return tuple(TrialOutcome(**o) for o in record.outcome["outcomes"])
