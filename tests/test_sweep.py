"""Sweep mechanics on cheap trials: executors agree, failures are data, lost workers, resume."""

from __future__ import annotations

import logging
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from core.errors import InputError, ParameterError
from core.sweep import Trial, make_executor, run_sweep
from core.sweep.executors import ProcessPoolSweepExecutor
from core.sweep.log import read_log


def draw(trial: Trial) -> dict:
    """A cheap seeded trial: a few draws from the trial's own stream."""
    rng = np.random.default_rng(np.random.SeedSequence(trial.seed).spawn(trial.index + 1)[-1])
    return {"value": float(rng.normal() * trial.perturbation["scale"]), "pid": os.getpid()}


def raise_on_odd(trial: Trial) -> dict:
    """Fails on odd indices, with a message naming the trial."""
    if trial.index % 2:
        raise RuntimeError(f"odd trial {trial.index}")
    return draw(trial)


def die_once(trial: Trial) -> dict:
    """Kills its own worker the first time a trial runs (a marker file remembers)."""
    marker = Path(trial.perturbation["markers"]) / trial.key
    if trial.index == 1 and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return draw(trial)


def count_calls(trial: Trial) -> dict:
    """Leaves one file per call, so a test can count what ran."""
    folder = Path(trial.perturbation["markers"])
    (folder / f"{trial.key}-{len(list(folder.glob(trial.key + '-*')))}").touch()
    return draw(trial)


def _trials(n: int, seed: int = 7, **extra) -> list[Trial]:
    return [Trial(i, f"t{i}", seed, {"scale": 1.0 + i, **extra}) for i in range(n)]


def _values(records) -> list[float]:
    return [r.outcome["value"] for r in records]


@pytest.fixture(scope="module")
def cluster():
    """A Dask LocalCluster of two single-thread worker processes, reached by its address."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=logging.ERROR) as c:
        yield c.scheduler_address


def test_in_process_results_come_back_in_trial_order_with_their_perturbation() -> None:
    with make_executor(1) as executor:
        records = run_sweep(draw, _trials(4), executor, progress=False)
    assert [r.index for r in records] == [0, 1, 2, 3]
    assert all(r.ok and r.attempts == 1 for r in records)
    assert records[2].perturbation == {"scale": 3.0} and records[2].seed == 7
    again = run_sweep(draw, _trials(4, seed=8), make_executor(1), progress=False)
    assert _values(again) != _values(records)


@pytest.mark.slow
def test_the_same_seed_gives_the_same_results_on_local_dask_and_one_job() -> None:
    with make_executor(1) as executor:
        alone = run_sweep(draw, _trials(4), executor, progress=False)
    with make_executor(2, cluster="local") as executor:
        spread = run_sweep(draw, _trials(4), executor, progress=False)
    assert _values(spread) == _values(alone)
    assert {r.outcome["pid"] for r in spread}.isdisjoint({os.getpid()})


def test_a_trial_that_raises_is_recorded_failed_and_the_sweep_goes_on(tmp_path) -> None:
    records = run_sweep(raise_on_odd, _trials(4), make_executor(1), log=tmp_path / "log.jsonl",
                        progress=False)
    assert [r.status for r in records] == ["ok", "failed", "ok", "failed"]
    assert records[1].error.startswith("RuntimeError: odd trial 1 (at ")
    assert records[1].outcome is None
    logged = read_log(tmp_path / "log.jsonl")
    assert logged["t3"].status == "failed" and logged["t3"].perturbation == {"scale": 4.0}


def test_a_killed_local_worker_is_replaced_and_its_trial_runs_again(tmp_path) -> None:
    trials = _trials(3, markers=str(tmp_path))
    with ProcessPoolSweepExecutor(2) as executor:
        records = run_sweep(die_once, trials, executor, progress=False)
    assert all(r.ok for r in records)
    assert records[1].attempts >= 2 and (tmp_path / "t1").exists()
    assert _values(records) == _values(run_sweep(draw, trials, make_executor(1), progress=False))


@pytest.mark.slow
def test_a_killed_dask_worker_is_retried_elsewhere(cluster, tmp_path) -> None:
    trials = _trials(3, markers=str(tmp_path))
    with make_executor(cluster=cluster) as executor:
        records = run_sweep(die_once, trials, executor, progress=False)
    assert all(r.ok for r in records) and (tmp_path / "t1").exists()
    assert _values(records) == _values(run_sweep(draw, trials, make_executor(1), progress=False))


def test_a_trial_that_always_kills_its_worker_fails_after_the_retries() -> None:
    with ProcessPoolSweepExecutor(2) as executor:
        records = run_sweep(_die_always, _trials(2), executor, max_lost=2, progress=False)
    assert all(r.status == "failed" for r in records)
    assert records[0].error.startswith("WorkerLost: 3 times") and records[0].attempts == 3


def _die_always(trial: Trial) -> dict:
    os.kill(os.getpid(), signal.SIGKILL)
    return {}


def test_resume_runs_only_what_the_log_lacks_and_gives_the_same_results(tmp_path) -> None:
    log = tmp_path / "log.jsonl"
    markers = tmp_path / "calls"
    markers.mkdir()
    trials = _trials(4, markers=str(markers))
    run_sweep(count_calls, trials[:2], make_executor(1), log=log, progress=False)
    with log.open("ab") as f:
        f.write(b'{"index": 2, "key": "t2", "se')  # a write cut off by the interruption
    resumed = run_sweep(count_calls, trials, make_executor(1), log=log, resume=True,
                        progress=False)
    assert sorted(p.name for p in markers.iterdir()) == ["t0-0", "t1-0", "t2-0", "t3-0"]
    assert _values(resumed) == _values(run_sweep(draw, trials, make_executor(1), progress=False))
    assert sorted(read_log(log)) == ["t0", "t1", "t2", "t3"]
    done = run_sweep(count_calls, trials, make_executor(1), log=log, resume=True, progress=False)
    assert len(list(markers.iterdir())) == 4 and _values(done) == _values(resumed)


def test_a_log_is_never_overwritten_nor_resumed_for_other_trials(tmp_path) -> None:
    log = tmp_path / "log.jsonl"
    run_sweep(draw, _trials(2), make_executor(1), log=log, progress=False)
    with pytest.raises(InputError, match="pass --resume"):
        run_sweep(draw, _trials(2), make_executor(1), log=log, progress=False)
    with pytest.raises(InputError, match="logged with seed 7 .* this sweep has seed 9"):
        run_sweep(draw, _trials(2, seed=9), make_executor(1), log=log, resume=True,
                  progress=False)
    with pytest.raises(ParameterError, match="--resume needs --log"):
        run_sweep(draw, _trials(2), make_executor(1), resume=True, progress=False)


def test_bad_executor_options_are_one_line_errors() -> None:
    with pytest.raises(ParameterError, match="--jobs must be an integer >= 1"):
        make_executor(0)
    with pytest.raises(InputError, match="tcp://HOST:8786"):
        make_executor(cluster="somewhere:8786")
