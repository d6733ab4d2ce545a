"""Skill graph as data: validation, primitive mirroring, triggers, debounce, safety edges."""

import numpy as np
import pytest

from core.errors import ParameterError, SkillError
from core.skills import (
    ArmCommand,
    ClipFixingParams,
    ClipTask,
    Edge,
    Measurement,
    Mirror,
    SkillGraph,
    SkillRunner,
    StatusThresholds,
    clip_fixing_graph,
    guard_edges,
    motion_only_graph,
    start_clip_fixing,
)
from core.skills.primitives import Error, EstablishContact, Hold, Move, PushIn, Stretch, Success
from core.skills.triggers import (
    AllOf,
    Always,
    ContactIs,
    ElapsedAbove,
    ForceNormAbove,
    PastMark,
    TensityIs,
    TravelAtLeast,
)

# Rotated skill frame: x' = world +y, u = world -x, so the follower mirror must act in that frame.
TASK = ClipTask(entry_world=[0.4, 0.0, 0.05], opening_world=[-1, 0, 0], tangent_world=[0, 1, 0])
X, U = TASK.tangent_world, TASK.opening_world
DT = 1e-3


def measurement(
    k: int, tension: float = 0.0, f_u: float = 0.0, depth: float = -0.01, extra=(0.0, 0.0, 0.0)
) -> Measurement:
    """Tick ``k`` with the leader ``depth`` past the entry and the given forces."""
    x = TASK.entry_world + 0.1 * X - depth * U
    return Measurement(k * DT, x, -tension * X + f_u * U + np.asarray(extra))


def context_runner(graph: SkillGraph) -> SkillRunner:
    return SkillRunner(graph, TASK, StatusThresholds(2.0, 5.0))


# ---- primitives and mirroring ---------------------------------------------------------------


def first_commands(primitive, k_ticks: int = 1):
    """Commands of ``primitive`` at a tick, through a one-node graph."""
    graph = SkillGraph(
        "one",
        (primitive, Success()),
        (Edge(primitive.name, "success", ElapsedAbove(100.0)),),
        primitive.name,
    )
    runner = context_runner(graph)
    for k in range(k_ticks):
        cmds = runner.step(measurement(k))
    return cmds


def test_stretch_follower_pulls_opposite_and_stands_still():
    cmds = first_commands(Stretch(4.0))
    np.testing.assert_allclose(cmds.leader.velocity_world, 0.0)
    np.testing.assert_allclose(cmds.leader.force_world_N, 4.0 * X)
    np.testing.assert_allclose(cmds.follower.velocity_world, 0.0)
    np.testing.assert_allclose(cmds.follower.force_world_N, -cmds.leader.force_world_N)
    assert Stretch.mirror is Mirror.STRETCH


def test_stretch_take_up_draws_the_leader_out_only_while_slack_and_only_so_far():
    graph = SkillGraph("s", (Stretch(4.0, 0.01, 0.03), Success()),
                       (Edge("stretch", "success", ElapsedAbove(100.0)),), "stretch")
    runner = context_runner(graph)  # T = 1 from 2 N of tension
    slack = runner.step(measurement(0, tension=0.0))
    np.testing.assert_allclose(slack.leader.velocity_world, 0.01 * X)
    # The follower holds its grasp (moving along -x' it would draw cable through the
    # fixtures behind) but keeps pulling with f_s.
    np.testing.assert_allclose(slack.follower.velocity_world, 0.0)
    np.testing.assert_allclose(slack.follower.force_world_N, -4.0 * X)
    np.testing.assert_allclose(slack.leader.force_world_N, 4.0 * X)
    taut = runner.step(measurement(1, tension=3.0))
    np.testing.assert_allclose(taut.leader.velocity_world, 0.0)
    # After 3 s at 1 cm/s each arm would be 3 cm out: the take-up stops there, slack or not.
    late = runner.step(Measurement(3.0, TASK.entry_world + 0.1 * X + 0.01 * U, np.zeros(3)))
    np.testing.assert_allclose(late.leader.velocity_world, 0.0)
    # The paper's stretch never moves.
    paper = first_commands(Stretch(4.0))
    np.testing.assert_allclose(paper.leader.velocity_world, 0.0)


def test_contact_establishment_follower_moves_the_same_and_keeps_stretching():
    cmds = first_commands(EstablishContact(4.0, 0.01))
    np.testing.assert_allclose(cmds.leader.velocity_world, -0.01 * U)
    np.testing.assert_allclose(cmds.follower.velocity_world, -0.01 * U)
    np.testing.assert_allclose(cmds.leader.force_world_N, 4.0 * X)
    np.testing.assert_allclose(cmds.follower.force_world_N, -4.0 * X)


def test_push_in_follower_pushes_the_same_and_keeps_stretching():
    cmds = first_commands(PushIn(4.0, 10.0))
    np.testing.assert_allclose(cmds.leader.velocity_world, 0.0)
    np.testing.assert_allclose(cmds.leader.force_world_N, 4.0 * X - 10.0 * U)
    np.testing.assert_allclose(cmds.follower.force_world_N, -4.0 * X - 10.0 * U)
    assert not cmds.leader.hold and not cmds.follower.hold


def test_move_follower_moves_the_same():
    cmds = first_commands(Move(4.0, 0.02, 0.04))
    np.testing.assert_allclose(cmds.follower.velocity_world, -0.02 * U)
    np.testing.assert_allclose(cmds.follower.force_world_N, -4.0 * X)


@pytest.mark.parametrize("end", [Success(), Error()])
def test_hold_nodes_hold_without_force(end):
    graph = SkillGraph("h", (Hold("init"), end), (Edge("init", end.name, TensityIs()),), "init")
    runner = context_runner(graph)
    commands = [runner.step(measurement(0)), runner.step(measurement(1, tension=3.0))]
    assert runner.node == end.name and runner.succeeded == end.succeeded
    for cmds in commands:  # Init, then the terminal node
        for cmd in (cmds.leader, cmds.follower):
            assert cmd.hold
            np.testing.assert_array_equal(cmd.velocity_world, 0.0)
            np.testing.assert_array_equal(cmd.force_world_N, 0.0)


def test_mirror_maps():
    v = np.array([1.0, 2.0, 3.0])
    for maps in (Mirror.SAME_KEEP_STRETCH.velocity, Mirror.SAME_KEEP_STRETCH.force):
        np.testing.assert_array_equal(maps(v), [-1.0, 2.0, 3.0])
    # The stretch: the force opposite, the follower still whatever the leader's velocity.
    np.testing.assert_array_equal(Mirror.STRETCH.velocity(v), 0.0)
    np.testing.assert_array_equal(Mirror.STRETCH.force(v), -v)


def test_arm_command_validation():
    with pytest.raises(ParameterError, match="holding"):
        ArmCommand([0, 0, 0.1], [0, 0, 0], hold=True)
    with pytest.raises(ParameterError, match="finite"):
        ArmCommand([0, 0, np.nan], [0, 0, 0])
    with pytest.raises(ParameterError, match="f_s_N must be > 0"):
        Stretch(0.0)


# ---- graph validation -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("nodes", "edges", "initial", "message"),
    [
        ((Hold("a"), Hold("a"), Success()), (), "a", "unique"),
        ((Hold("a"), Success()), (Edge("a", "success", Always()),), "b", "initial node"),
        ((Hold("a"), Success()), (Edge("a", "nowhere", Always()),), "a", "unknown node"),
        (
            (Hold("a"), Success()),
            (Edge("a", "success", Always()), Edge("success", "a", Always())),
            "a",
            "terminal node",
        ),
        ((Hold("a"), Hold("b"), Success()), (Edge("a", "success", Always()),), "a", "no way out"),
        (
            (Hold("a"), Hold("b")),
            (Edge("a", "b", Always()), Edge("b", "a", Always())),
            "a",
            "no terminal",
        ),
    ],
)
def test_graph_validation(nodes, edges, initial, message):
    with pytest.raises(SkillError, match=message):
        SkillGraph("bad", nodes, edges, initial)


def test_clip_fixing_graph_is_the_papers_graph():
    graph = clip_fixing_graph(ClipFixingParams(debounce_s=0.0))
    assert [n.name for n in graph.nodes] == [
        "init",
        "stretch",
        "establish_contact",
        "push_in",
        "success",
        "error",
    ]
    main = [e.description for e in graph.edges if e.target != "error"]
    assert main == [
        "init -> stretch [always]",
        "stretch -> establish_contact [T = 1]",
        "establish_contact -> push_in [C = 1]",
        "push_in -> success [past x_c along -u and C = 0 and T = 1]",
    ]
    marks = [e.mark for e in graph.edges if e.mark]
    assert marks == ["x_c"]
    # Safety edges from every non-terminal node, ahead of its own edges.
    for node in ("init", "stretch", "establish_contact", "push_in"):
        out = graph.outgoing(node)
        assert [e.trigger.description for e in out[:2]] == ["|f_ext| > 30 N", "t > 15 s"]
        assert all(e.target == "error" for e in out[:2])
    assert graph.outgoing("success") == () and graph.outgoing("error") == ()


def test_motion_only_graph_moves_regardless_of_contact():
    graph = motion_only_graph(ClipFixingParams(debounce_s=0.0))
    main = [e.description for e in graph.edges if e.target != "error"]
    assert main == [
        "init -> stretch [always]",
        "stretch -> move [T = 1]",
        "move -> done [travel >= 0.04 m along -u]",
    ]
    assert not any(isinstance(e.trigger, ContactIs) for e in graph.edges)


def test_guard_edges_skip_terminal_nodes():
    nodes = (Hold("a"), Stretch(3.0), Success(), Error())
    edges = guard_edges(nodes, "error", (ForceNormAbove(20.0),))
    assert [(e.source, e.target) for e in edges] == [("a", "error"), ("stretch", "error")]


# ---- triggers ---------------------------------------------------------------------------------


def test_trigger_descriptions():
    assert TensityIs().description == "T = 1"
    assert ContactIs(False).description == "C = 0"
    assert ForceNormAbove(30.0).description == "|f_ext| > 30 N"
    assert ElapsedAbove(15.0).description == "t > 15 s"
    assert PastMark("x_c", 0.001).description == "past x_c + 0.001 m along -u"
    assert TravelAtLeast(0.04).description == "travel >= 0.04 m along -u"
    assert AllOf((TensityIs(), ContactIs())).description == "T = 1 and C = 1"
    with pytest.raises(ParameterError, match="AllOf"):
        AllOf(())


def test_past_mark_needs_the_mark():
    graph = SkillGraph("m", (Hold("a"), Success()), (Edge("a", "success", PastMark("x_c")),), "a")
    with pytest.raises(ParameterError, match="x_c"):
        context_runner(graph).step(measurement(0))


def test_debounce_needs_the_trigger_held_for_its_time_and_marks_the_first():
    graph = SkillGraph(
        "d",
        (Hold("a"), Success()),
        (Edge("a", "success", TensityIs(), hold_s=3 * DT, mark="x_t"),),
        "a",
    )
    runner = context_runner(graph)
    tensions = [3.0, 3.0, 0.0, 3.0, 3.0, 3.0]  # interrupted after two ticks, then three in a row
    nodes = []
    for k, t in enumerate(tensions):
        runner.step(measurement(k, tension=t, depth=0.001 * k))
        nodes.append(runner.node)
    assert nodes == ["a"] * 5 + ["success"]
    assert runner.transitions[0].t_s == pytest.approx(5 * DT)
    # The mark is the leader position at the first tick of the run of three (k = 3).
    assert TASK.depth(runner.marks["x_t"]) == pytest.approx(0.003)



@pytest.mark.parametrize(("dt_s", "ticks"), [(1e-3, 10), (2e-3, 5), (4e-3, 3)])
def test_a_debounce_in_seconds_means_the_same_time_at_any_control_rate(dt_s, ticks):
    graph = SkillGraph(
        "d", (Hold("a"), Success()), (Edge("a", "success", TensityIs(), hold_s=0.010),), "a"
    )
    runner = context_runner(graph)
    x = TASK.entry_world + 0.1 * X + 0.01 * U
    runner.step(Measurement(0.0, x, np.zeros(3)))  # a tick before the trigger holds
    nodes = []
    for k in range(1, ticks + 1):
        runner.step(Measurement(k * dt_s, x, -3.0 * X))
        nodes.append(runner.node)
    # 10 ms of holding: ten 1 ms ticks, five 2 ms ticks, three 4 ms ticks (12 ms, the first
    # tick period at or past 10 ms).
    assert nodes == ["a"] * (ticks - 1) + ["success"]
    assert runner.transitions[0].t_s == pytest.approx(ticks * dt_s)

# ---- safety edges and runner misuse ---------------------------------------------------------


@pytest.mark.parametrize(
    ("node", "stay"),  # forces (tension, f_u) under which the node keeps running
    [
        ("init", None),
        ("stretch", (0.0, 0.0)),
        ("establish_contact", (3.0, 0.0)),
        ("push_in", (3.0, 6.0)),
    ],
)
def test_force_above_F_max_sends_any_node_to_error(node, stay):
    runner = start_clip_fixing(TASK, ClipFixingParams(debounce_s=0.0, hysteresis_N=0.0))
    # Drive to ``node``: init -> stretch (tick 0), T = 1 (tick 1), C = 1 (tick 2).
    order = ["init", "stretch", "establish_contact", "push_in"]
    script = [(0.0, 0.0), (3.0, 0.0), (3.0, 6.0)][: order.index(node)]
    for k, (tension, f_u) in enumerate(script):
        runner.step(measurement(k, tension, f_u))
    assert runner.node == node
    k = len(script)
    tension, f_u = stay or (0.0, 0.0)

    def side(norm):  # the z force that makes |f_ext| = norm
        return np.sqrt(norm**2 - tension**2 - f_u**2)

    if stay:
        runner.step(measurement(k, tension, f_u, extra=(0.0, 0.0, side(29.99))))
        assert runner.node == node
        k += 1
    runner.step(measurement(k, tension, f_u, extra=(0.0, 0.0, side(30.01))))
    assert runner.node == "error" and runner.done and not runner.succeeded
    last = runner.transitions[-1]
    assert (last.source, last.trigger) == (node, "|f_ext| > 30 N")
    assert last.values["f_norm_N"] > 30.0


def test_time_above_t_max_sends_to_error():
    runner = start_clip_fixing(TASK, ClipFixingParams(t_max_s=0.5, debounce_s=0.0))
    k = 0
    while not runner.done:
        runner.step(Measurement(0.1 * k, TASK.entry_world, [0, 0, 0]))
        k += 1
    assert runner.node == "error"
    assert runner.transitions[-1].source == "stretch"  # never taut
    assert runner.transitions[-1].values["t_s"] == pytest.approx(0.6)
    assert k == 7  # t = 0.5 s is not yet above t_max


def test_runner_rejects_time_going_backwards_and_steps_after_the_end():
    runner = start_clip_fixing(TASK, ClipFixingParams(t_max_s=0.5))
    runner.step(measurement(1))
    with pytest.raises(SkillError, match="increase"):
        runner.step(measurement(1))
    runner.step(Measurement(1.0, TASK.entry_world, [0, 0, 0]))
    assert runner.node == "error"
    with pytest.raises(SkillError, match="already ended"):
        runner.step(Measurement(2.0, TASK.entry_world, [0, 0, 0]))
