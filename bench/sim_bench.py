"""Real-time factor of the full work cell: two impedance-controlled arms, cable, 4 clips.

Two phases, each timed separately (wall time split into physics, control and sensing):

- free motion: the cable rests on the board far from the clips, both arms sweep their TCPs
  above the board under impedance control (the coarse physics step, by default the control period);
- clip contact: the cable lies against the four clips' mouths, where the contact phase
  switches to the fine step (0.5 ms by default), while the arms sweep the same way.

The arms do not carry the cable in this benchmark; it measures the cost of simulating the
whole cell (arms, cable, clips and their contacts) under each step.

``rtf_bare`` is the physical limit: the same scenes, from the same states, stepped by
``mj_step`` alone (the actuators hold the last tick's torques; no control, no sensing). Bare and
controlled stepping alternate in chunks of ``CHUNK_TICKS`` ticks within one run: each bare chunk
starts from a copy of the controlled state and steps as many physics steps as the controlled
chunk after it, so a shared machine's load slows both alike and the overhead ratio
``rtf_bare / rtf`` stays meaningful. The load average is reported with the numbers, and the
``*_cpu`` fields give the same factors from this process's CPU time instead of wall time (what
the run would reach with a core to itself).

Usage: ``python bench/sim_bench.py [--seconds 2] [--control-dt 0.002] [--physics-dt DT]
[--fine-dt 0.0005] [--json]`` (the free-motion physics step defaults to the control period).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import mujoco
import numpy as np

from core.planning.layout import CurvatureProfile, Fixture, Layout
from core.planning.params import PlanParams
from core.sim.cable import CableParams
from core.sim.cell import Cell, CellConfig
from core.sim.cell_state import ArmCommand
from core.sim.scene import build_scene

CLIP_Y = 0.2
CLIP_XS = (0.2, 0.3, 0.4, 0.5)
#: Control ticks per alternation of bare and controlled stepping.
CHUNK_TICKS = 50


def _layout() -> Layout:
    points = np.array([[0.1, CLIP_Y], [0.6, CLIP_Y]])
    zeros = np.zeros(2)
    fixtures = tuple(
        Fixture(f"F{i + 1}", np.array([x, CLIP_Y]), x - 0.1, np.array([0.0, -1.0]), "curvature")
        for i, x in enumerate(CLIP_XS)
    )
    return Layout(
        points=points, length=0.5, params=PlanParams(),
        curvature=CurvatureProfile(np.array([0.0, 0.5]), zeros, zeros),
        fixtures=fixtures, shape_cost=0.0, converged=True, max_span=0.1,
    )


def _command(cell: Cell, homes: dict[str, np.ndarray], k: int) -> None:
    """A new target every 10 ms: a 0.5 Hz, 5 cm sweep along x, the arms in opposition."""
    t = k * cell.config.control_dt_s
    for arm, sign in (("leader", 1.0), ("follower", -1.0)):
        target = homes[arm].copy()
        target[0, 3] += sign * 0.05 * math.sin(math.pi * t)
        cell.set_command(arm, ArmCommand(T_board_tcp=target))


def _bare_chunk(cell: Cell, bare: mujoco.MjData, ticks: int) -> tuple[float, float, float]:
    """Step a copy of the cell's state ``ticks`` control periods by mj_step alone.

    The physics step is the one the cell's contact phase chose for the state. Returns the wall
    time, this process's CPU time and the simulated time, in [s].
    """
    mujoco.mj_copyData(bare, cell.model, cell.data)
    steps = ticks * round(cell.config.control_dt_s / cell.model.opt.timestep)
    wall, cpu = time.perf_counter(), time.process_time()
    mujoco.mj_step(cell.model, bare, nstep=steps)
    return (time.perf_counter() - wall, time.process_time() - cpu,
            steps * cell.model.opt.timestep)


def _run(cell: Cell, seconds: float) -> dict[str, float]:
    homes = {a: cell.state().arm(a).T_board_tcp.copy() for a in ("leader", "follower")}
    dt = cell.config.control_dt_s
    every = max(1, round(0.01 / dt))  # ticks between new targets
    cell.step()  # the contact phase picks its step for the starting state
    before = dict(vars(cell.timings))
    bare = mujoco.MjData(cell.model)
    ticks = round(seconds / dt)
    wall = cpu = bare_wall = bare_cpu = bare_sim = 0.0
    for start in range(0, ticks, CHUNK_TICKS):
        chunk = range(start, min(ticks, start + CHUNK_TICKS))
        dt_wall, dt_cpu, dt_sim = _bare_chunk(cell, bare, len(chunk))
        bare_wall += dt_wall
        bare_cpu += dt_cpu
        bare_sim += dt_sim
        t0, c0 = time.perf_counter(), time.process_time()
        for k in chunk:
            if k % every == 0:
                _command(cell, homes, k)
            cell.step()
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
    spent = {k: vars(cell.timings)[k] - before[k] for k in before}
    return {
        "rtf": seconds / wall,
        "rtf_bare": bare_sim / bare_wall,
        # The same from this process's CPU time: what a core to itself would give.
        "rtf_cpu": seconds / cpu,
        "rtf_bare_cpu": bare_sim / bare_cpu,
        "physics_s": spent["physics_s"],
        "control_s": spent["control_s"],
        "sensing_s": spent["sensing_s"],
        "fine_share": spent["fine_simulated_s"] / seconds,
        "wall_s": wall,
    }


def main() -> None:
    """Time both phases and print a table (or the JSON summary)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated time per phase")
    parser.add_argument("--control-dt", type=float, default=CellConfig.control_dt_s,
                        help="control period in [s] (the physics steps divide it)")
    parser.add_argument("--physics-dt", type=float, default=None,
                        help="physics step in free motion in [s] (default: the control period)")
    parser.add_argument("--fine-dt", type=float, default=CellConfig.fine_dt_s,
                        help="physics step near the clips in [s]")
    parser.add_argument("--json", action="store_true", help="print the JSON summary only")
    args = parser.parse_args()

    cable = CableParams()
    layout = _layout()
    y_free = 0.03
    free_points = np.array([[-0.15, y_free, cable.radius_m], [0.85, y_free, cable.radius_m]])
    y_clip = CLIP_Y - 0.006  # the cable touching the clips' mouths (they open toward -y)
    scene_free = build_scene(layout, cable=cable, cable_points=free_points)
    entry_z = scene_free.clips[0].entry_world[2]
    clip_points = np.array([[-0.15, y_clip, entry_z], [0.85, y_clip, entry_z]])
    scene_clip = build_scene(layout, cable=cable, cable_points=clip_points)

    physics_dt = args.control_dt if args.physics_dt is None else args.physics_dt
    config = CellConfig(control_dt_s=args.control_dt, physics_dt_s=physics_dt,
                        fine_dt_s=args.fine_dt)
    load_before = os.getloadavg()
    free = _run(Cell(scene_free, config), args.seconds)
    clip = _run(Cell(scene_clip, config), args.seconds)
    load = [round(v, 2) for v in os.getloadavg()]
    if args.json:
        print(json.dumps({
            "rtf": round(free["rtf"], 3), "rtf_clip": round(clip["rtf"], 3),
            "rtf_bare": round(free["rtf_bare"], 3), "rtf_bare_clip": round(clip["rtf_bare"], 3),
            "overhead": round(free["rtf_bare"] / free["rtf"], 3),
            "overhead_clip": round(clip["rtf_bare"] / clip["rtf"], 3),
            "rtf_cpu": round(free["rtf_cpu"], 3), "rtf_clip_cpu": round(clip["rtf_cpu"], 3),
            "rtf_bare_cpu": round(free["rtf_bare_cpu"], 3),
            "rtf_bare_clip_cpu": round(clip["rtf_bare_cpu"], 3),
            "physics_s": round(free["physics_s"], 3), "control_s": round(free["control_s"], 3),
            "sensing_s": round(free["sensing_s"], 3),
            "control_dt_s": args.control_dt, "physics_dt_s": physics_dt,
            "fine_dt_s": args.fine_dt, "seconds": args.seconds,
            "loadavg_before": [round(v, 2) for v in load_before], "loadavg": load,
        }))
        return
    print(f"{'phase':<14}{'RTF':>7}{'bare':>7}{'ratio':>7}{'cpu RTF':>8}{'bare':>7}"
          f"{'physics s':>11}{'control s':>11}{'sensing s':>11}{'fine step':>11}")
    for name, row in (("free motion", free), ("clip contact", clip)):
        print(f"{name:<14}{row['rtf']:>7.2f}{row['rtf_bare']:>7.2f}"
              f"{row['rtf_bare'] / row['rtf']:>7.2f}{row['rtf_cpu']:>8.2f}"
              f"{row['rtf_bare_cpu']:>7.2f}{row['physics_s']:>11.3f}"
              f"{row['control_s']:>11.3f}{row['sensing_s']:>11.3f}{row['fine_share']:>10.0%}")
    print(f"({args.seconds:g} s simulated per phase, {1 / args.control_dt:g} Hz control, 2 arms, "
          f"{cable.n_segments}-segment cable, {len(CLIP_XS)} clips; os.getloadavg() = "
          f"{', '.join(f'{v:.2f}' for v in load)})")


if __name__ == "__main__":
    main()
