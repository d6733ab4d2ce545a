"""Clip fixing on synthetic force streams: thresholds, debounces, the seen seat, validation."""

import numpy as np
import pytest
from clip_task import EXACT, TASK, U, X

from core.errors import ParameterError, SkillError
from core.skills import (
    ArmCommands,
    ClipFixingParams,
    Measurement,
    start_clip_fixing,
    start_motion_only,
)
from core.skills.triggers import ShapeInSeat

DT = 1e-3


def reading(k: int, tension: float, f_u: float, depth: float) -> Measurement:
    """Tick ``k``: leader ``depth`` past the entry along -u, with the given forces."""
    return Measurement(k * DT, TASK.entry_world + 0.1 * X - depth * U, -tension * X + f_u * U)


class Script:
    """Feeds (tension, f_u, depth) rows to a runner, one tick each, counting ticks."""

    def __init__(self, runner):
        self.runner = runner
        self.k = 0

    def feed(self, *rows):
        for tension, f_u, depth in rows:
            self.runner.step(reading(self.k, tension, f_u, depth))
            self.k += 1
        return self.runner.node


def at_push_in(params=EXACT, depth_c=0.002):
    """A contact-aware runner that entered push in with x_c at ``depth_c``."""
    script = Script(start_clip_fixing(TASK, params))
    script.feed((0.0, 0.0, -0.01), (3.0, 0.0, -0.01), (3.0, 6.0, depth_c))
    assert script.runner.node == "push_in"
    return script


# ---- thresholds on synthetic streams --------------------------------------------------------


def test_stretching_ends_the_tick_tension_exceeds_F_s():
    script = Script(start_clip_fixing(TASK, EXACT))
    nodes = [script.feed((t, 0.0, -0.01)) for t in (0.0, 1.0, 1.999, 2.0, 2.001, 2.5)]
    assert nodes == ["stretch"] * 4 + ["establish_contact"] * 2
    log = script.runner.transitions
    assert [(tr.source, tr.target) for tr in log] == [
        ("init", "stretch"),
        ("stretch", "establish_contact"),
    ]
    assert log[1].t_s == pytest.approx(4 * DT)
    assert log[1].values["tension_N"] == pytest.approx(2.001)
    assert log[1].values["T"] == 1.0


def test_contact_establishment_ends_the_tick_f_u_exceeds_F_c_and_records_x_c():
    script = Script(start_clip_fixing(TASK, EXACT))
    script.feed((0.0, 0.0, -0.01), (3.0, 0.0, -0.01))
    rows = [
        (3.0, 0.0, -0.002),
        (3.0, 2.0, 0.0),
        (3.0, 5.0, 0.001),
        (3.0, 5.001, 0.0015),
        (3.0, 7.0, 0.002),
    ]
    nodes = [script.feed(row) for row in rows]
    assert nodes == ["establish_contact"] * 3 + ["push_in"] * 2
    contact = script.runner.transitions[-1]
    assert (contact.source, contact.target) == ("establish_contact", "push_in")
    assert contact.values == {"C": 1.0, "f_u_N": pytest.approx(5.001)}
    assert contact.t_s == pytest.approx(5 * DT)
    np.testing.assert_allclose(script.runner.marks["x_c"], TASK.entry_world + 0.1 * X - 0.0015 * U)


def test_contact_is_ignored_while_the_cable_is_slack():
    script = Script(start_clip_fixing(TASK, EXACT))
    script.feed((0.0, 0.0, -0.01), (3.0, 0.0, -0.01))
    assert script.feed((1.0, 9.0, 0.001), (1.5, 9.0, 0.001)) == "establish_contact"
    assert script.feed((3.0, 9.0, 0.001)) == "push_in"


@pytest.mark.parametrize(
    ("row", "seated"),
    [
        ((3.0, 4.99, 0.002), False),  # f_u < F_c but not further than x_c (equal depth)
        ((3.0, 4.99, 0.001), False),  # f_u < F_c but shallower than x_c
        ((3.0, 7.00, 0.004), False),  # past x_c but still in contact
        ((1.0, 4.99, 0.004), False),  # both, but slack: C is not trusted
        ((3.0, 4.99, 0.004), True),  # both conditions of eq. (lose_contact)
        ((3.0, -2.0, 0.0021), True),
    ],
)
def test_push_in_ends_only_when_past_x_c_and_out_of_contact(row, seated):
    script = at_push_in()
    assert script.feed(row) == ("success" if seated else "push_in")
    if seated:
        last = script.runner.transitions[-1]
        assert last.trigger == "past x_c along -u and C = 0 and T = 1"
        assert last.values["past_x_c_m"] == pytest.approx(row[2] - 0.002)
        assert last.values["f_u_N"] == pytest.approx(row[1])
        assert script.runner.succeeded
        assert script.runner.commands.leader.hold and script.runner.commands.follower.hold


# The routing clip's seat: 2 mm (the camera's margin) to 20 mm behind the entry, 5 mm of height.
SEEN = ShapeInSeat(behind_m=0.002, depth_m=0.02, half_height_m=0.005)


def cable_across(depth_m: float, height_m: float = 0.0) -> np.ndarray:
    """S_t straight along x' through the clip, ``depth_m`` behind the entry along -u."""
    along = np.linspace(-0.1, 0.1, 21)[:, None]
    return TASK.entry_world + along * X - depth_m * U + height_m * np.cross(X, U)


@pytest.mark.parametrize(
    ("shape", "seated"),
    [
        (None, False),  # nothing perceived yet
        (cable_across(0.008), True),  # in the seat
        (cable_across(0.001), False),  # between the lips, inside the camera's margin
        (cable_across(0.025), False),  # behind the back wall
        (cable_across(0.008, height_m=0.012), False),  # lying on top of the clip
    ],
)
def test_push_in_also_ends_when_the_shape_runs_through_the_seat(shape, seated):
    script = at_push_in(EXACT.replace(seen_seat=SEEN))
    # Pressed on the back wall: f_u stays above F_c, so the paper's exit never holds.
    script.runner.step(Measurement(script.k * DT, TASK.entry_world + 0.1 * X - 0.01 * U,
                                   -3.0 * X + 7.4 * U, shape_world=shape))
    assert script.runner.node == ("success" if seated else "push_in")
    if seated:
        last = script.runner.transitions[-1]
        assert last.trigger.startswith("S_t in the seat")
        assert last.values["seat_depth_m"] == pytest.approx(0.008)
    assert at_push_in().feed((3.0, 7.4, 0.01)) == "push_in"  # without it, the paper's graph


def test_the_seen_seat_must_hold_its_own_time():
    script = at_push_in(EXACT.replace(seen_seat=SEEN, seen_seat_s=0.003))
    nodes = []
    for shape in (cable_across(0.008), cable_across(0.001), cable_across(0.008),
                  cable_across(0.008), cable_across(0.008)):
        script.runner.step(Measurement(script.k * DT, TASK.entry_world + 0.1 * X - 0.01 * U,
                                       -3.0 * X + 7.4 * U, shape_world=shape))
        script.k += 1
        nodes.append(script.runner.node)
    assert nodes == ["push_in"] * 4 + ["success"]  # the look between the lips restarts it


def test_shape_in_seat_validation():
    with pytest.raises(ParameterError, match="depth_m"):
        ShapeInSeat(behind_m=0.01, depth_m=0.005, half_height_m=0.005)
    with pytest.raises(ParameterError, match="half_height_m"):
        ShapeInSeat(behind_m=0.0, depth_m=0.02, half_height_m=0.0)
    with pytest.raises(ParameterError, match="seen_seat"):
        ClipFixingParams(seen_seat=0.02)
    with pytest.raises(ParameterError, match="seen_seat_s"):
        ClipFixingParams(seen_seat=SEEN, seen_seat_s=-0.001)


def test_default_debounce_waits_ten_ms_and_marks_the_first():
    params = ClipFixingParams()
    assert params.debounce_s == 0.010 and params.hysteresis_N == 1.0
    script = Script(start_clip_fixing(TASK, params))
    script.feed((0.0, 0.0, -0.01), *[(3.0, 0.0, -0.01)] * 10)
    assert script.runner.node == "establish_contact"
    depths = 0.001 + 0.0001 * np.arange(10)
    nodes = [script.feed((3.0, 6.0, d)) for d in depths]
    assert nodes == ["establish_contact"] * 9 + ["push_in"]
    assert TASK.depth(script.runner.marks["x_c"]) == pytest.approx(depths[0])
    # Inside the 1 N band, contact is kept: f_u = 4.5 N does not seat the cable.
    assert script.feed(*[(3.0, 4.5, 0.004)] * 20) == "push_in"
    assert script.feed(*[(3.0, 3.9, 0.004)] * 9) == "push_in"
    assert script.feed((3.0, 3.9, 0.004)) == "success"


def test_trace_records_every_tick():
    script = at_push_in()
    script.feed((3.0, 4.0, 0.004))
    trace = script.runner.trace
    assert len(trace) == 4
    np.testing.assert_allclose(trace.t_s, [0.0, DT, 2 * DT, 3 * DT])
    np.testing.assert_allclose(trace.f_u_N, [0.0, 0.0, 6.0, 4.0])
    np.testing.assert_allclose(trace.tension_N, [0.0, 3.0, 3.0, 3.0])
    np.testing.assert_allclose(trace.depth_m, [-0.01, -0.01, 0.002, 0.004])
    np.testing.assert_allclose(trace.f_ext_N[2], -3.0 * X + 6.0 * U)
    assert trace.node.tolist() == ["stretch", "establish_contact", "push_in", "success"]
    assert trace.tensity.tolist() == [False, True, True, True]
    assert trace.contact.tolist() == [False, False, True, False]
    data = trace.to_dict()
    assert sorted(data) == sorted(
        ["t", "f_ext", "f_u", "tension", "depth", "tensity", "contact", "node"]
    )
    assert data["node"][-1] == "success" and len(data["f_ext"][0]) == 3
    assert [t.to_dict()["to"] for t in script.runner.transitions] == [
        "stretch",
        "establish_contact",
        "push_in",
        "success",
    ]


def test_motion_only_commands_exactly_4_cm_whatever_the_contact():
    runner = start_motion_only(TASK, EXACT)
    target = TASK.entry_world + 0.1 * X + 0.01 * U  # 1 cm above the entry
    follower_travel = 0.0
    k = 0
    while not runner.done:
        # Perfect tracking, and the clip pushes back hard all along the move: ignored.
        f_u = 8.0 if runner.node == "move" else 0.0
        cmds = runner.step(Measurement(k * DT, target, -3.0 * X + f_u * U))
        target = target + cmds.leader.velocity_world * DT
        follower_travel += float(cmds.follower.velocity_world @ -U) * DT
        k += 1
    assert runner.node == "done" and runner.succeeded
    assert TASK.depth(target) == pytest.approx(0.03, abs=1e-12)
    assert follower_travel == pytest.approx(0.04, abs=1e-12)
    last = runner.transitions[-1]
    assert (last.source, last.target) == ("move", "done")
    assert last.values["travel_m"] == pytest.approx(0.04, abs=1e-12)
    # Tick 0 leaves init, tick 1 enters move, 4000 periods of 10 um, tick 4001 ends it.
    assert k == 4002


def test_step_primitive_runs_one_node_at_a_time():
    rows = iter(
        [
            (0.0, 0.0, -0.01),
            (1.0, 0.0, -0.01),
            (3.0, 0.0, -0.01),
            (3.0, 2.0, 0.0),
            (3.0, 6.0, 0.001),
            (3.0, 7.0, 0.002),
            (3.0, 1.0, 0.005),
        ]
    )

    class Replay:
        k = 0

        def measure(self):
            return reading(self.k, *next(rows))

        def apply(self, commands):
            assert isinstance(commands, ArmCommands)
            self.k += 1

    runner, plant = start_clip_fixing(TASK, EXACT), Replay()
    steps = []
    while not runner.done:
        tr = runner.step_primitive(plant)
        steps.append((tr.target, plant.k))
    assert steps == [("stretch", 1), ("establish_contact", 3), ("push_in", 5), ("success", 7)]


def test_step_primitive_gives_up_after_max_ticks():
    class Still:
        k = 0

        def measure(self):
            return reading(self.k, 0.0, 0.0, -0.01)

        def apply(self, commands):
            self.k += 1

    runner, plant = start_clip_fixing(TASK, EXACT), Still()
    runner.step_primitive(plant)
    with pytest.raises(SkillError, match="not left within 50 ticks"):
        runner.step_primitive(plant, max_ticks=50)


def test_params_validation():
    with pytest.raises(ParameterError, match="below the stretching force"):
        ClipFixingParams(F_s_N=4.0, f_s_N=4.0)
    with pytest.raises(ParameterError, match="below the push force"):
        ClipFixingParams(f_p_N=5.0)
    with pytest.raises(ParameterError, match="must exceed"):
        ClipFixingParams(F_max_N=10.0)
    with pytest.raises(ParameterError, match="hysteresis_N must be below"):
        ClipFixingParams(hysteresis_N=2.5)
    with pytest.raises(ParameterError, match="debounce_s"):
        ClipFixingParams(debounce_s=-0.001)
    assert ClipFixingParams().replace(F_c_N=6.0).to_dict()["F_c_N"] == 6.0
