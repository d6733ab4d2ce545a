"""The clip experiment: grasp, both strategies in the simulator, the JSON, trials, the CLI."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from core.cli import main
from core.errors import ParameterError, SceneError, SkillError
from core.experiments.clip_setup import ClipSetupParams, prepare_clip_setup
from core.experiments.clip_test import (
    ClipTestConfig,
    cable_depth_m,
    run_strategy,
)
from core.experiments.strategies import STRATEGIES, Strategy, make_strategy
from core.experiments.trials import TrialOutcome, TrialRanges, sample_trials, summarize
from core.skills import (
    CONTACT_AWARE,
    MOTION_ONLY,
    ClipFixingParams,
    ClipTask,
    Measurement,
    clip_fixing_graph,
)
from core.skills.triggers import AllOf, PastMark

RUN_KEYS = {"strategy", "success", "seated", "contact_stages", "peak_force", "final_depth",
            "seat_depth", "back_wall_contact", "duration", "trace"}


@pytest.fixture(scope="module")
def setup():
    return prepare_clip_setup()


@pytest.fixture(scope="module")
def runs(setup):
    """Each strategy's run on the nominal setup, made once on first use."""
    cache = {}

    def run(strategy):
        if strategy not in cache:
            cache[strategy] = run_strategy(setup, strategy, ClipTestConfig())
        return cache[strategy]

    return run


@pytest.mark.slow
def test_both_grippers_hold_the_cable_at_the_clip_height(setup):
    state = setup.cell.state()
    entry_z = setup.clip.entry_world[2]
    for arm in ("leader", "follower"):
        a = state.arm(arm)
        assert a.gripper.grasped
        assert a.gripper.width_m == pytest.approx(setup.params.cable.diameter_m, abs=1e-3)
        assert a.tcp_position[2] == pytest.approx(entry_z, abs=1e-3)
    # The cable hangs on the fingers: the true force on each hand is about its carried weight.
    weight = setup.params.cable.mass_kg * 9.81
    total_z = state.leader.wrench_true[2] + state.follower.wrench_true[2]
    assert total_z == pytest.approx(-weight, rel=0.2)


@pytest.mark.slow
def test_contact_aware_skill_seats_the_cable_in_one_contact_stage(setup, runs):
    run = runs(CONTACT_AWARE)
    assert run.success and run.seated and run.final_node == "success"
    assert run.contact_stages == 1
    assert not run.back_wall_contact and run.peak_wall_force_N == 0.0
    assert run.seat_depth_m == pytest.approx(0.0035)
    assert run.seat_depth_m < run.final_depth_m < setup.params.clip.depth_m - 0.002
    assert run.estimator_rms_N < 0.5
    d = run.to_dict()
    assert set(d) == RUN_KEYS and set(d["trace"]) == {"t", "f_u", "f_true_u", "node"}
    assert len(d["trace"]["t"]) == len(d["trace"]["f_u"]) == len(d["trace"]["node"])
    json.dumps(d)


@pytest.mark.slow
def test_position_controlled_baseline_hits_the_back_wall_with_a_higher_second_peak(setup, runs):
    run = runs(MOTION_ONLY)
    assert run.final_node == "done"
    assert run.back_wall_contact and run.final_wall_force_N > 1.0
    # Past the seat, within 2.5 mm of pressing the cable's axis onto the wall.
    wall = setup.params.clip.depth_m - setup.params.cable.radius_m
    assert wall - 0.0025 < run.final_depth_m < wall + 0.0005
    # Two stages: the rise at the lips, the snap, then a second, higher rise at the back wall,
    # higher also than the contact-aware skill's one peak.
    f_u, depth = np.array(run.trace.f_u_N), np.array(run.trace.depth_m)
    snap = int(np.argmax(depth > 0.0))
    at_lips, at_wall = f_u[:snap].max(), f_u[snap:].max()
    assert run.contact_stages == 2
    assert at_wall > at_lips + 2.0
    assert run.peak_force_N == at_wall > runs(CONTACT_AWARE).peak_force_N + 2.0


@pytest.mark.slow
def test_cable_depth_is_where_the_axis_crosses_the_clip_middle_plane(setup):
    clip = setup.clip
    u, along = clip.opening_world, clip.axis_world
    points = clip.entry_world - 0.007 * u + np.outer(np.linspace(-0.05, 0.05, 5), along)
    assert cable_depth_m(clip, points) == pytest.approx(0.007)
    assert math.isnan(cable_depth_m(clip, points[:2]))


def test_setup_rejects_grasps_on_the_clip_or_each_other():
    with pytest.raises(SceneError, match="finger pads closer"):
        ClipSetupParams(leader_offset_m=0.015)
    with pytest.raises(SceneError, match="wrists"):
        ClipSetupParams(leader_offset_m=0.03, follower_offset_m=0.03)


def test_trial_samples_depend_on_the_seed_only_and_stay_in_range():
    ranges = TrialRanges()
    a, b = sample_trials(20, 5, ranges), sample_trials(20, 5, ranges)
    assert a == b and a != sample_trials(20, 6, ranges)
    assert sample_trials(3, 5, ranges) == a[:3]  # trial i does not depend on n
    for s in a:
        assert max(abs(v) for v in s.clip_error_m) <= ranges.clip_error_m
        assert abs(s.clip_error_rad) <= ranges.clip_error_rad
        assert 0.5 <= s.stiffness_scale <= 2.0 and 0.2 <= s.friction <= 0.4
    config = a[0].config(ClipTestConfig())
    assert config.setup.clip_error_m == a[0].clip_error_m
    assert config.setup.clip.friction == a[0].friction
    assert config.plant.force_noise_N == 0.5
    assert config.setup.cable.bending_stiffness_Nm2 == pytest.approx(
        6e-4 * a[0].stiffness_scale)


def test_trial_statistics():
    outcomes = (
        TrialOutcome(1, CONTACT_AWARE, False, False, True, 9.0, 2.0, "error"),
        TrialOutcome(0, CONTACT_AWARE, True, True, False, 7.0, 0.0, "success"),
        TrialOutcome(0, MOTION_ONLY, True, True, True, 8.0, 4.0, "done"),
    )
    stats = summarize(outcomes)
    assert stats[CONTACT_AWARE].to_dict() == {
        "n": 2, "success_rate": 0.5, "back_wall_hits": 1, "peak_force": [7.0, 9.0]}
    assert stats[CONTACT_AWARE].peak_quantiles_N((0.0, 0.5, 1.0)) == (7.0, 8.0, 9.0)
    assert stats[MOTION_ONLY].n == 1 and stats[MOTION_ONLY].back_wall_hits == 1


@pytest.mark.parametrize("argv", [["--jobs", "0"], ["--trials", "0"]])
def test_cli_rejects_bad_counts_with_exit_2(argv, capsys):
    assert main(["clip-test", *argv]) == 2
    assert "must be an integer >= 1" in capsys.readouterr().err


# ---- the strategies ------------------------------------------------------------------------

TASK = ClipTask(entry_world=[0.5, 0.2, 0.03], opening_world=[0, 1, 0], tangent_world=[1, 0, 0])
EXACT = ClipFixingParams(debounce_s=0.0, hysteresis_N=0.0)


def _feed(runner, rows):
    """Step ``runner`` once per (tension, f_u, leader depth past the entry) row."""
    x, u = TASK.tangent_world, TASK.opening_world
    for tension, f_u, depth in rows:
        k = len(runner.trace.t_s)
        runner.step(Measurement(k * 1e-3, TASK.entry_world - depth * u, -tension * x + f_u * u))
    return runner.node


def _at_push_in(margin_m, check_s=None):
    """A contact-aware runner with the seat check that entered push in with x_c at 2 mm."""
    params = EXACT.replace(seat_margin_m=margin_m, seat_check_s=check_s)
    runner = make_strategy(CONTACT_AWARE, params).start(TASK, params)
    assert _feed(runner, [(0.0, 0.0, -0.01), (3.0, 0.0, -0.01), (3.0, 6.0, 0.002)]) == "push_in"
    return runner


@pytest.mark.parametrize(("margin_m", "past_m", "node"), [
    (0.0035, 0.0030, "push_in"),  # contact lost but not yet 3.5 mm past x_c
    (0.0035, 0.0036, "success"),
    (0.0, 0.0005, "success"),  # the paper's plain test: any travel past x_c
])
def test_seat_margin_delays_success_until_the_leader_is_that_far_past_x_c(margin_m, past_m, node):
    runner = _at_push_in(margin_m)
    assert _feed(runner, [(3.0, 1.0, 0.002 + past_m)]) == node


def test_seat_check_needs_the_exit_condition_for_the_whole_check():
    runner = _at_push_in(0.0035, check_s=0.005)
    seated = (3.0, 1.0, 0.006)
    # Four ticks out of contact, one back in (a cable hovering at the lips' ridge): no success.
    assert _feed(runner, [seated] * 4 + [(3.0, 5.5, 0.006)]) == "push_in"
    assert _feed(runner, [seated] * 4) == "push_in"
    assert _feed(runner, [seated]) == "success"
    assert runner.transitions[-1].t_s == pytest.approx(12e-3)


def test_seat_check_changes_only_the_push_in_exit():
    graph = clip_fixing_graph(EXACT)
    checked = clip_fixing_graph(EXACT.replace(seat_margin_m=0.004, seat_check_s=0.030))
    changed = [(a, b) for a, b in zip(graph.edges, checked.edges, strict=True) if a != b]
    assert len(changed) == 1
    old, new = changed[0]
    assert (new.source, new.target, new.hold_s) == ("push_in", "success", 0.030)
    assert isinstance(new.trigger, AllOf)
    marks = [p for p in new.trigger.parts if isinstance(p, PastMark)]
    assert [m.margin_m for m in marks] == [0.004]
    assert checked.nodes == graph.nodes and checked.name == graph.name
    margin_only = clip_fixing_graph(EXACT.replace(seat_margin_m=0.004))
    assert margin_only.edges[-1].hold_s == old.hold_s


def test_strategies_and_their_position_control():
    assert make_strategy(CONTACT_AWARE, EXACT).position_controlled_from is None
    baseline = make_strategy(MOTION_ONLY, EXACT)
    assert baseline.position_controlled_from == "move" and baseline.name == MOTION_ONLY
    with pytest.raises(ParameterError, match="unknown strategy"):
        make_strategy("blind", EXACT)
    with pytest.raises(SkillError, match="no node"):
        Strategy(clip_fixing_graph(EXACT), "move")
    default = ClipTestConfig()
    assert default.skill_seat_margin_m == pytest.approx(0.0035)  # lip radius + cable radius
    assert ClipTestConfig(seat_margin_m=0.0).skill_seat_margin_m == 0.0
    assert default.strategy(CONTACT_AWARE).graph.outgoing("push_in")[-1].hold_s == 0.030


# ---- false successes of the paper's exit in trials 12 and 0 (seed 0) ----------------------

@pytest.fixture(scope="module")
def trial_setups():
    """Prepared starts of trials of seed 0, made once each on first use."""
    cache = {}

    def setup_of(index, at_1khz=False):
        key = (index, at_1khz)
        if key not in cache:
            base = _at_1khz() if at_1khz else ClipTestConfig()
            config = sample_trials(index + 1, 0)[index].config(base)
            cache[key] = prepare_clip_setup(config.setup), config
        return cache[key]

    return setup_of


def _at_1khz() -> ClipTestConfig:
    """The clip test on the cell's earlier rates: 1 kHz control, 1 ms / 0.25 ms physics."""
    setup = ClipSetupParams()
    cell = dataclasses.replace(setup.cell, control_dt_s=1e-3, physics_dt_s=1e-3,
                               fine_dt_s=2.5e-4)
    return ClipTestConfig(setup=dataclasses.replace(setup, cell=cell))


@pytest.mark.slow
@pytest.mark.parametrize(("index", "margin_m", "check_s"), [
    (12, 0.0, 0.010),  # friction 0.22, the clip 1.9 mm closer and turned 4.6 deg: the paper's exit
    (0, None, 0.010),  # clip 2.7 mm closer, soft cable: the margin alone, the plain debounce
])
def test_a_weaker_exit_stops_with_the_cable_stuck_in_the_mouth(trial_setups, index, margin_m,
                                                                check_s):
    # Measured on the cell's 1 kHz rates, where these trials showed the false success; the
    # seat check's own test below runs at the default rates.
    setup, config = trial_setups(index, at_1khz=True)
    weaker = dataclasses.replace(config, seat_margin_m=margin_m, seat_check_s=check_s)
    run = run_strategy(setup, CONTACT_AWARE, weaker)
    assert run.final_node == "success" and not run.seated and not run.success
    assert -0.002 < run.final_depth_m < 0.0  # in front of the lips' ridge


@pytest.mark.slow
@pytest.mark.parametrize("index", [12, 0])
def test_the_seat_check_carries_the_cable_over_the_lips(trial_setups, index):
    # The same trials as the test above, on the default rates: the stage count follows the
    # skill's latched contact (its band and debounce), so a push whose f_u crosses F_c and
    # stays above the release level is one stage.
    setup, config = trial_setups(index)
    run = run_strategy(setup, CONTACT_AWARE, config)
    assert run.success and run.seated and run.contact_stages == 1
    assert not run.back_wall_contact


# ---- trials as a sweep (the trial itself replaced by a cheap stand-in) ----------------------

def _fake_trial(sample, base=None):
    """A stand-in for both strategies, determined by the perturbation alone."""
    peak = 5.0 + 10.0 * sample.stiffness_scale
    if sample.index == 2:
        raise RuntimeError("simulated crash in trial 2")
    return tuple(TrialOutcome(sample.index, s, s == CONTACT_AWARE, True, s == MOTION_ONLY,
                              peak + k, 0.0, "success") for k, s in enumerate(STRATEGIES))


def test_trials_cli_keeps_each_perturbation_logs_failures_and_resumes(tmp_path, monkeypatch,
                                                                      capsys):
    monkeypatch.setattr("core.experiments.trials.run_trial", _fake_trial)
    log, out = tmp_path / "t.jsonl", tmp_path / "t.json"
    argv = ["clip-test", "--trials", "4", "--seed", "3", "--log", str(log), "--out", str(out)]
    assert main(argv) == 0
    doc = json.loads(out.read_text())
    samples = sample_trials(4, 3)
    assert [t["perturbation"]["stiffness_scale"] for t in doc["per_trial"]] == [
        s.stiffness_scale for s in samples]
    assert doc["per_trial"][1]["perturbation"]["clip_error_m"] == list(samples[1].clip_error_m)
    assert doc["failed"] == 1 and doc["per_trial"][2]["status"] == "failed"
    assert "simulated crash in trial 2" in doc["per_trial"][2]["error"]
    assert doc["trials"][CONTACT_AWARE]["n"] == 3  # statistics over the completed trials
    assert doc["trials"][CONTACT_AWARE]["peak_force"] == [
        5.0 + 10.0 * samples[i].stiffness_scale for i in (0, 1, 3)]
    lines = log.read_text().splitlines()
    assert len(lines) == 4 and all(json.loads(line)["seed"] == 3 for line in lines)
    assert "trial 2 failed" in capsys.readouterr().out
    monkeypatch.setattr("core.experiments.trials.run_trial", _explode)  # nothing may run again
    assert main([*argv, "--resume"]) == 0
    assert json.loads(out.read_text())["trials"] == doc["trials"]
    assert main(argv) == 2  # the log holds results: refused without --resume
    assert "pass --resume" in capsys.readouterr().err


def _explode(sample, base=None):
    raise AssertionError(f"trial {sample.index} ran again after --resume")
