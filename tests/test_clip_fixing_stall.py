"""Push in's stall exit: contact held with the leader not moving along -u ends in Error early."""

import numpy as np
import pytest
from clip_task import TASK, U, X

from core.errors import ParameterError
from core.skills import ClipFixingParams, Measurement, start_clip_fixing

DT = 2e-3
STALL = ClipFixingParams(debounce_s=0.0, hysteresis_N=0.0, stall_s=0.1)


def _runner_at_push_in(params):
    """A runner fed to push in (contact at 2 mm depth); returns it and the next tick index."""
    runner = start_clip_fixing(TASK, params)
    for k, (tension, f_u, depth) in enumerate(((0.0, 0.0, -0.01), (3.0, 0.0, -0.01),
                                               (3.0, 6.0, 0.002))):
        runner.step(Measurement(k * DT, TASK.entry_world + 0.1 * X - depth * U,
                                -tension * X + f_u * U))
    assert runner.node == "push_in"
    return runner, 3


def _push(runner, k0, depths_m, f_u_N=7.0):
    """Feed push-in ticks at the given leader depths until the skill ends; the node after each."""
    nodes = []
    for k, depth in enumerate(depths_m, start=k0):
        runner.step(Measurement(k * DT, TASK.entry_world + 0.1 * X - depth * U,
                                -3.0 * X + f_u_N * U))
        nodes.append(runner.node)
        if runner.done:
            break
    return nodes


def test_a_push_that_stalls_in_contact_ends_in_error_after_stall_s():
    runner, k = _runner_at_push_in(STALL)
    ticks = round(STALL.stall_s / DT)
    nodes = _push(runner, k, np.full(ticks + 2, 0.01))
    assert "error" in nodes
    # The depth jumped from 2 mm to 10 mm on the first push tick (a speed): the stall starts
    # after it, and fires once it has held stall_s.
    assert nodes.index("error") == ticks
    last = runner.transitions[-1]
    assert last.source == "push_in" and last.target == "error"
    assert last.trigger.startswith("C = 1 and leader stalled")
    assert not runner.succeeded


def test_a_moving_push_or_the_papers_graph_does_not_stall():
    runner, k = _runner_at_push_in(STALL)
    ticks = round(2 * STALL.stall_s / DT)
    moving = 0.002 + 0.005 * DT * np.arange(1, ticks + 1)  # 5 mm/s along -u
    assert set(_push(runner, k, moving)) == {"push_in"}
    paper, k = _runner_at_push_in(STALL.replace(stall_s=None))
    assert set(_push(paper, k, np.full(ticks, 0.01))) == {"push_in"}


def test_stall_parameters_are_validated():
    with pytest.raises(ParameterError, match="stall_s"):
        ClipFixingParams(stall_s=0.0)
    with pytest.raises(ParameterError, match="stall_speed_m_s"):
        ClipFixingParams(stall_speed_m_s=-1.0)
