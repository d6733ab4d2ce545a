import mujoco
import numpy as np
import pytest

from core.errors import ParameterError, SceneError
from core.sim.cable import CableParams, add_cable, configure_cable_options
from core.sim.clip import ClipParams, entry_for_hold
from core.sim.clip_build import add_clip
from core.sim.clip_rig import build_clip_rig
from core.sim.clip_seats import ClipSeats
from core.sim.contact import ContactPhase

SHORT_CABLE = CableParams(length_m=0.3, n_segments=12)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"entry_gap_m": 0.004}, "narrower than the cable diameter"),
        ({"depth_m": 0.005}, "no seat behind the lips"),
        ({"retention_N": 50.0}, "exceeds the"),
        ({"jaw_stiffness_N_m": -1.0}, "jaw_stiffness_N_m must be > 0"),
        ({"friction": -0.1}, "friction must be >= 0"),
        ({"platform_height_m": 0.0}, "platform_height_m must be > 0"),
    ],
)
def test_bad_clip_parameters_are_rejected_with_the_reason(changes, message):
    with pytest.raises(ParameterError, match=message):
        ClipParams(**changes)


def test_snap_force_grows_with_jaw_stiffness_and_friction():
    base = ClipParams()
    assert 5.0 < base.snap_force_N < 20.0
    assert ClipParams(jaw_stiffness_N_m=50_000).snap_force_N == pytest.approx(
        2 * base.snap_force_N
    )
    assert ClipParams(friction=0.0).snap_force_N < base.snap_force_N


def _spec_with_clip(u=(0.0, 1.0), board_height=0.01):
    spec = mujoco.MjSpec()
    configure_cable_options(spec, 2.5e-4)
    clip = add_clip(spec, "c1", np.array([0.3, 0.2]), np.array(u), ClipParams(),
                    board_height=board_height)
    return spec, clip


def test_clip_geometry_faces_u_with_the_back_wall_two_centimetres_behind():
    spec, clip = _spec_with_clip(u=(0.0, 2.0))
    assert np.allclose(clip.opening_world, [0.0, 1.0, 0.0])
    assert np.allclose(clip.axis_world, [-1.0, 0.0, 0.0])
    assert np.allclose(clip.entry_world[:2], [0.3, 0.2])
    assert clip.entry_world[2] > 0.01 + ClipParams().platform_height_m
    assert np.allclose(clip.entry_world - clip.back_wall_world, [0.0, 0.02, 0.0])
    assert np.allclose(clip.entry_world - clip.seat_world, [0.0, 0.0035, 0.0])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    wall = model.geom("c1/back_wall").id
    inner_face = data.geom_xpos[wall] + model.geom_size[wall][0] * clip.opening_world
    assert np.allclose(inner_face, clip.back_wall_world, atol=1e-9)
    assert np.allclose(clip.jaw_openings_m(model, data), 0.0)


def test_hold_depth_is_the_middle_of_the_seated_cables_travel():
    clip = ClipParams(depth_m=0.02, lip_radius_m=0.0015, cable_diameter_m=0.004)
    # Free from 3.5 mm (just behind the lips) to 18 mm (against the wall): the middle, 10.75 mm.
    assert clip.hold_depth_m == pytest.approx(0.01075)
    assert np.allclose(entry_for_hold([0.3, 0.2], [0.0, 2.0], clip), [0.3, 0.21075])
    with pytest.raises(ParameterError, match="non-zero"):
        entry_for_hold([0.3, 0.2], [0.0, 0.0], clip)


def test_clip_state_is_seated_only_for_a_cable_inside_the_seat():
    _, clip = _spec_with_clip()
    along = np.linspace(-0.1, 0.1, 9)[:, None] * clip.axis_world

    def line_through(point):
        return point + along

    u = clip.opening_world
    assert clip.state(None, None, line_through(clip.seat_world)) == "seated"
    assert clip.state(None, None, line_through(clip.back_wall_world + 0.003 * u)) == "seated"
    assert clip.state(None, None, line_through(clip.entry_world + 0.004 * u)) == "empty"
    assert clip.state(None, None, line_through(clip.back_wall_world - 0.004 * u)) == "empty"
    assert clip.state(None, None, line_through(clip.seat_world + [0, 0, 0.01])) == "empty"
    # A margin behind the lip line (for a measured centre line) moves the seat's front back.
    just_behind = line_through(clip.entry_world - 0.001 * u)
    assert clip.state(None, None, just_behind) == "seated"
    assert clip.state(None, None, just_behind, behind_m=0.002) == "empty"
    with pytest.raises(ParameterError, match="behind_m"):
        clip.state(None, None, just_behind, behind_m=-0.001)


def test_all_clips_at_once_give_each_clips_own_state():
    """ClipSeats applies ClipHandle.state's rule to several clips: the same answers."""
    spec = mujoco.MjSpec()
    configure_cable_options(spec, 2.5e-4)
    clips = [add_clip(spec, f"c{i}", np.array(xy), np.array(u), ClipParams(), board_height=0.01)
             for i, (xy, u) in enumerate([((0.2, 0.2), (0.0, 1.0)), ((0.4, 0.2), (1.0, 1.0)),
                                          ((0.3, 0.3), (-1.0, 0.0))])]
    seats = ClipSeats(clips)
    rng = np.random.default_rng(3)
    seen = set()
    for k in range(300):
        clip = clips[k % len(clips)]
        # Lines through each clip near its seat, mouth and back wall, tilted and shifted.
        centre = clip.entry_world - rng.uniform(-0.005, 0.025) * clip.opening_world
        centre = centre + [0.0, 0.0, rng.uniform(-0.004, 0.004)]
        axis = clip.axis_world + rng.normal(scale=0.3, size=3)
        line = centre + np.linspace(-0.1, 0.1, 21)[:, None] * axis
        behind = float(rng.choice([0.0, 0.002]))
        expected = tuple(c.state(None, None, line, behind_m=behind) for c in clips)
        assert seats.states(line, behind_m=behind) == expected
        seen.add(expected[k % len(clips)])
    assert seen == {"seated", "empty"}
    assert ClipSeats([]).states(np.zeros((3, 3))) == ()


def test_bad_clip_placement_is_rejected():
    spec = mujoco.MjSpec()
    with pytest.raises(ParameterError, match="opening_u must be a non-zero"):
        add_clip(spec, "c", np.zeros(2), np.zeros(2), ClipParams())
    moving = spec.worldbody.add_body(name="moving", pos=[0.1, 0, 0])
    with pytest.raises(SceneError, match="moving"):
        add_clip(moving, "c", np.zeros(2), np.array([1.0, 0.0]), ClipParams())


@pytest.fixture(scope="module")
def pushed_in():
    """A motion-only 4 cm push at 5 cm/s, as the paper's baseline: force profile and rig."""
    rig = build_clip_rig(SHORT_CABLE, ClipParams())
    u = rig.clip.opening_world
    t, f, states = [], [], []
    while rig.data.time < 0.8:
        rig.move_hands(-u * 0.05 * rig.data.time)
        mujoco.mj_step(rig.model, rig.data)
        t.append(rig.data.time)
        f.append(rig.force_u_N())
        states.append(rig.state())
    return rig, np.array(t), np.array(f), np.array(states)


@pytest.mark.slow
def test_push_in_force_rises_above_5N_then_falls_after_the_snap(pushed_in):
    rig, t, f, states = pushed_in
    snap = int(np.argmax(states == "seated"))
    assert states[snap:].tolist() == ["seated"] * (len(states) - snap)
    peak = int(np.argmax(f[:snap]))
    assert f[peak] > 5.0
    assert f[peak] == pytest.approx(rig.clip.params.snap_force_N, rel=0.25)
    window = (t > t[peak]) & (t < t[peak] + 0.02)
    assert f[window].min() < 1.0  # the lips let go within 20 ms
    free = (t > t[snap] + 0.01) & (t < t[snap] + 0.05)
    assert np.all(f[free] < 5.0)
    assert f[-1] > 10.0  # the motion-only push then runs into the back wall


@pytest.mark.parametrize("low_m", [0.003, 0.005, 0.007])
def test_a_cable_pushed_in_below_the_mouth_never_passes_under_the_seat(low_m):
    """A cable held low meets the lower lip, the seat's floor or the platform, never a gap.

    The platform once had MuJoCo's soft default contact: a cable 3 mm low sank into it and slid
    under the floor and the back wall at about 1 N, so the skill's contact test never fired.
    """
    dt = 5e-4  # the routing cell's fine step, with the clip's solref at two steps
    rig = build_clip_rig(SHORT_CABLE, ClipParams(depth_m=0.012), timestep_s=dt)
    rig.model.geom_solref[rig.clip.geom_ids(rig.model), 0] = 2.0 * dt
    u = rig.clip.opening_world
    deepest_m, peak_N = 0.0, 0.0
    while rig.data.time < 1.2:  # down by low_m in 0.1 s, then 4 cm along -u at 5 cm/s
        t = rig.data.time
        push = 0.05 * min(max(t - 0.1, 0.0), 0.8)
        rig.move_hands(np.array([0.0, 0.0, -low_m]) * min(t / 0.1, 1.0) - push * u)
        mujoco.mj_step(rig.model, rig.data)
        deepest_m = min(deepest_m, float(rig.centre_clip()[0]))
        peak_N = max(peak_N, rig.force_u_N())
    assert deepest_m > -rig.clip.params.depth_m  # never past the back wall's inner face
    assert peak_N > 5.0  # the clip resists the push as the skill's contact test needs


@pytest.mark.slow
def test_a_seated_cable_stays_under_gravity_and_a_light_pull_and_leaves_above_retention():
    rig = build_clip_rig(SHORT_CABLE, ClipParams())
    u = rig.clip.opening_world
    while rig.data.time < 0.5:
        rig.move_hands(-u * min(0.05 * rig.data.time, 0.025))
        mujoco.mj_step(rig.model, rig.data)
    assert rig.state() == "seated"
    rig.release()
    beside = [rig.model.body(f"{rig.cable.flex_name}_{i}").id for i in (5, 7)]
    retention = rig.clip.params.retention_N

    def run(seconds, force_of_time):
        t0 = rig.data.time
        while rig.data.time < t0 + seconds:
            rig.data.xfrc_applied[beside, :3] = 0.5 * force_of_time(rig.data.time - t0) * u
            mujoco.mj_step(rig.model, rig.data)
            if rig.state() != "seated":
                return rig.data.time - t0
        return None

    assert run(0.4, lambda _: 0.0) is None  # gravity alone
    assert run(0.4, lambda _: 0.5 * retention) is None  # a light pull
    rate = 20.0  # N/s
    popped_after = run(1.5, lambda s: rate * s)
    assert popped_after is not None
    assert rate * popped_after > retention
    assert np.isfinite(rig.data.qpos).all()


@pytest.mark.slow
def test_contact_phase_switches_to_the_fine_step_only_near_the_clip():
    rig = build_clip_rig(SHORT_CABLE, ClipParams(), timestep_s=1e-3, standoff_m=0.03)
    phase = ContactPhase(rig.cable, [rig.clip])
    assert phase.update(rig.model, rig.data) is False
    assert rig.model.opt.timestep == 1e-3
    assert phase.clearance_m(rig.model, rig.data) == pytest.approx(0.03, abs=1e-3)
    u = rig.clip.opening_world
    switched_at = None
    while rig.data.time < 0.6:
        rig.move_hands(-u * 0.1 * rig.data.time)
        if phase.update(rig.model, rig.data) and switched_at is None:
            switched_at = phase.clearance_m(rig.model, rig.data)
        mujoco.mj_step(rig.model, rig.data)
    assert switched_at is not None and 0.0 < switched_at < phase.enter_m
    assert rig.model.opt.timestep == phase.fine_step_s
    clip_geom = rig.model.geom("clip/floor").id
    assert rig.model.geom_solref[clip_geom, 0] == pytest.approx(2 * phase.fine_step_s)
    assert rig.state() == "seated"


@pytest.mark.slow
def test_contact_phase_measures_again_only_when_the_cable_could_have_arrived(monkeypatch):
    rig = build_clip_rig(SHORT_CABLE, ClipParams(), timestep_s=1e-3, standoff_m=0.03)
    phase = ContactPhase(rig.cable, [rig.clip], max_cable_speed_m_s=1.0)
    calls = []
    measure = phase.clearance_m
    monkeypatch.setattr(phase, "clearance_m", lambda m, d: calls.append(d.time) or measure(m, d))
    for _ in range(100):  # 0.1 s at rest, 2 cm outside the entry margin
        phase.update(rig.model, rig.data)
        mujoco.mj_step(rig.model, rig.data)
    # Every check may wait (clearance - enter_m) / speed ~ 20 ms: about 5 checks, not 100.
    assert 3 <= len(calls) <= 8
    assert np.all(np.diff(calls) >= 0.019)
    mujoco.mj_resetData(rig.model, rig.data)
    rig.cable.place(rig.model, rig.data)
    phase.update(rig.model, rig.data)
    assert calls[-1] == 0.0, "a reset (time going back) forces a new measurement"


def test_contact_phase_rejects_steps_that_do_not_nest():
    spec = mujoco.MjSpec()
    configure_cable_options(spec, 1e-3)
    x = np.linspace(0, 1, 3)
    cable = add_cable(spec, CableParams(), np.stack([x, 0 * x, 0 * x + 0.1], 1))
    with pytest.raises(ParameterError, match="whole multiple"):
        ContactPhase(cable, [], fine_step_s=3e-4, coarse_step_s=1e-3)
    with pytest.raises(ParameterError, match="exit_m"):
        ContactPhase(cable, [], enter_m=0.02, exit_m=0.01)


@pytest.mark.slow
@pytest.mark.timeout(900)  # about 20 s of CPU; minutes of wall time on a loaded machine
def test_seeded_clip_trials_succeed_without_a_back_wall_hit_and_an_honest_estimate():
    """Fidelity pin for speed work: a seeded robustness trial of the contact-aware skill.

    ``bench/clip_trials_bench.py`` and ``clipwright clip-test --trials 50`` give the full rate
    (the project's bar: 95 % or more, no back-wall hit); this one trial fails as soon as a
    change to the physics, the control rate or the observer breaks a typical trial. The
    estimator's RMS error against the true contact force stays within 0.5 N.
    """
    from core.experiments.clip_test import ClipTestConfig, run_clip_test
    from core.experiments.strategies import CONTACT_AWARE
    from core.experiments.trials import sample_trials

    for sample in sample_trials(1, seed=0):
        (run,) = run_clip_test(sample.config(ClipTestConfig()), strategies=(CONTACT_AWARE,)).runs
        assert run.success and run.seated, (sample.index, run.final_node)
        assert not run.back_wall_contact, sample.index
        assert run.contact_stages == 1, sample.index
        assert run.estimator_rms_N < 0.5, sample.index
