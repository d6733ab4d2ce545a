"""The clip experiment: grasp, both strategies in the simulator, the JSON, trials, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from core.cli import main
from core.errors import SceneError
from core.experiments.clip_setup import ClipSetupParams, prepare_clip_setup
from core.experiments.clip_test import (
    ClipTestConfig,
    cable_depth_m,
    run_strategy,
)
from core.experiments.trials import TrialOutcome, TrialRanges, sample_trials, summarize
from core.skills import CONTACT_AWARE, MOTION_ONLY

RUN_KEYS = {"strategy", "success", "seated", "contact_stages", "peak_force", "final_depth",
            "seat_depth", "back_wall_contact", "duration", "trace"}


@pytest.fixture(scope="module")
def setup():
    return prepare_clip_setup()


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
def test_contact_aware_skill_seats_the_cable_in_one_contact_stage(setup):
    run = run_strategy(setup, CONTACT_AWARE, ClipTestConfig())
    assert run.success and run.seated and run.final_node == "success"
    assert run.contact_stages == 1
    assert not run.back_wall_contact
    assert run.seat_depth_m == pytest.approx(0.0035)
    assert run.seat_depth_m < run.final_depth_m < setup.params.clip.depth_m - 0.002
    assert run.estimator_rms_N < 0.5
    d = run.to_dict()
    assert set(d) == RUN_KEYS and set(d["trace"]) == {"t", "f_u", "f_true_u", "node"}
    assert len(d["trace"]["t"]) == len(d["trace"]["f_u"]) == len(d["trace"]["node"])
    json.dumps(d)


@pytest.mark.slow
def test_motion_only_baseline_drives_the_cable_into_the_back_wall(setup):
    run = run_strategy(setup, MOTION_ONLY, ClipTestConfig())
    assert run.final_node == "done"
    assert run.back_wall_contact
    # Pressed against the wall: the cable's axis one radius in front of it.
    wall = setup.params.clip.depth_m - setup.params.cable.radius_m
    assert run.final_depth_m == pytest.approx(wall, abs=1e-3)
    # The second rise of force: after the snap, f_u climbs again while the arms keep moving.
    f_u = np.array(run.trace.f_u_N)
    snap = int(np.argmax(f_u))
    low = snap + int(np.argmin(f_u[snap:]))
    assert f_u[-1] > f_u[low] + 3.0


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
        TrialOutcome(0, CONTACT_AWARE, True, False, 7.0, "success"),
        TrialOutcome(1, CONTACT_AWARE, False, True, 9.0, "error"),
        TrialOutcome(0, MOTION_ONLY, True, True, 8.0, "done"),
    )
    stats = summarize(outcomes)
    assert stats[CONTACT_AWARE].to_dict() == {
        "n": 2, "success_rate": 0.5, "back_wall_hits": 1, "peak_force": [7.0, 9.0]}
    assert stats[MOTION_ONLY].n == 1 and stats[MOTION_ONLY].back_wall_hits == 1


@pytest.mark.parametrize("argv", [["--jobs", "0"], ["--trials", "0"]])
def test_cli_rejects_bad_counts_with_exit_2(argv, capsys):
    assert main(["clip-test", *argv]) == 2
    assert "must be an integer >= 1" in capsys.readouterr().err
