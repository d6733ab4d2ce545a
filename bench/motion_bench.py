"""Follower planning time per move (IK + joint planner + simplification); target median <= 0.2 s.

The board carries a 4-fixture layout planned for a 0.73 m wave, with its clips and a cable. For
every fixture psi_i and every trial, the observed cable V_t is the desired shape shifted
sideways by a few millimetres with noise; the leader stands at its tracking pose (IK from its
previous configuration), and the follower makes the two moves of the shape-tracking skill:

- ``approach``: from its previous configuration (the last grasp, or the ready pose) to the
  pose above the grasp point at d(M_free, M_fixture) (leader moving), and
- ``descend``: from there down to the grasp pose at M_fixture (leader at the fixture).

Usage: python bench/motion_bench.py [--trials N] [--algorithm aorrtc|rrtstar]
       [--max-tilt-deg D] [--grasp-distance M] [--json]
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from core.control.robot_model import RobotModel
from core.errors import PlanningError
from core.motion.collision import CollisionChecker
from core.motion.ik import IkSolver
from core.motion.pose_planner import PosePlanner
from core.motion.rrt import JointPlanner, RrtParams
from core.motion.tracking_poses import TrackingParams, tracking_poses
from core.planning.planner import plan_fixtures
from core.sim.cable import CableParams
from core.sim.scene import build_scene

READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
FINGERS_OPEN_M = 0.04
FINGERS_ON_CABLE_M = 0.002
CLEARANCE_M = 0.005


def wave(n: int = 400) -> np.ndarray:
    """A 0.73 m wave across the board that the planner gives 4 fixtures."""
    t = np.linspace(0.0, 1.0, n)
    return np.c_[0.08 + 0.54 * t, 0.2 + 0.09 * np.sin(2 * np.pi * 1.25 * t)]


def observed_cable(desired: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """V_t: V* shifted along its normals by up to 5 mm, with 1 mm noise."""
    d = np.gradient(desired, axis=0)
    normal = np.c_[-d[:, 1], d[:, 0]] / np.linalg.norm(d, axis=1)[:, None]
    return desired + rng.uniform(-0.005, 0.005) * normal + rng.normal(0.0, 0.001, desired.shape)


def run(trials: int, algorithm: str, seed: int, tracking: dict) -> list[dict]:
    layout = plan_fixtures(wave())
    scene = build_scene(layout, cable=CableParams(length_m=1.0), check_reach=False)
    leader, follower = scene.arms["leader"], scene.arms["follower"]
    top = max(c.T_world_clip[2, 3] + c.bounds_clip()[1][2] for c in scene.clips)
    params = TrackingParams(
        fixture_height_m=float(top), free_height_m=float(top) + 0.09, **tracking
    )
    ik_leader = IkSolver(RobotModel(leader.T_board_base))
    follower_model = RobotModel(follower.T_board_base)
    checker = CollisionChecker(scene.model, follower, clearance_m=CLEARANCE_M)
    checker.set_fingers(leader, FINGERS_ON_CABLE_M)
    checker.set_fingers(follower, FINGERS_OPEN_M)
    joint_planner = JointPlanner(checker, follower_model.arm_limits, RrtParams(algorithm=algorithm))
    planner = PosePlanner(IkSolver(follower_model), joint_planner)
    rng = np.random.default_rng(seed)
    rows = []
    for trial in range(trials):
        observed = observed_cable(layout.points, rng)
        q_leader, q_follower = READY.copy(), READY.copy()
        for i in range(len(layout.fixtures)):
            for kind, phase in (("approach", "moving"), ("descend", "at_fixture")):
                poses = tracking_poses(
                    layout.points, observed, layout.fixture_positions, i, params=params, phase=phase
                )
                lead = ik_leader.solve(poses.leader.T_board_tcp, q_ref=q_leader)
                if not lead.converged:
                    raise PlanningError(f"leader IK failed for fixture {i} ({phase})")
                q_leader = lead.q
                checker.set_joints(leader, q_leader)
                row = {"trial": trial, "fixture": i, "move": kind}
                try:
                    move = planner.plan(q_follower, poses.follower.T_board_tcp)
                except PlanningError as exc:
                    rows.append(row | {"ok": False, "error": str(exc)})
                    continue
                q_follower = move.ik.q
                rows.append(row | {
                    "ok": True, "method": move.path.method, "time_s": move.total_time_s,
                    "ik_s": move.ik_time_s, "path_rad": move.path.length_rad,
                })
    return rows


def summary(rows: list[dict], label: str) -> dict:
    ok = [r for r in rows if r["ok"]]
    times = np.array([r["time_s"] for r in ok]) if ok else np.array([math.nan])
    return {
        "moves": label, "n": len(rows), "success": len(ok) / max(len(rows), 1),
        "median_ms": float(np.median(times) * 1e3), "p90_ms": float(np.percentile(times, 90) * 1e3),
        "max_ms": float(np.max(times) * 1e3),
        "ik_median_ms": float(np.median([r["ik_s"] for r in ok]) * 1e3) if ok else math.nan,
        "sampled": sum(r["method"] != "straight" for r in ok),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--algorithm", choices=("aorrtc", "rrtstar"), default="aorrtc")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-tilt-deg", type=float, default=45.0)
    parser.add_argument("--grasp-distance", type=float, default=0.08, help="l_p in [m]")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args()
    tracking = {
        "max_tilt_rad": math.radians(args.max_tilt_deg), "grasp_distance_m": args.grasp_distance
    }
    rows = run(args.trials, args.algorithm, args.seed, tracking)
    table = [summary(rows, "all")] + [
        summary([r for r in rows if r["move"] == kind], kind) for kind in ("approach", "descend")
    ]
    if args.json:
        print(json.dumps({"algorithm": args.algorithm, "summary": table, "moves": rows}, indent=1))
        return
    print(f"algorithm {args.algorithm}, {args.trials} trials, 4 fixtures, clearance "
          f"{CLEARANCE_M * 1000:.0f} mm, max tilt {args.max_tilt_deg:g} deg, "
          f"l_p {args.grasp_distance:g} m")
    print(f"{'moves':>9} {'n':>4} {'success':>8} {'median ms':>10} {'p90 ms':>8} {'max ms':>8} "
          f"{'IK ms':>6} {'sampled':>8}")
    for s in table:
        print(f"{s['moves']:>9} {s['n']:>4} {s['success']:>8.0%} {s['median_ms']:>10.1f} "
              f"{s['p90_ms']:>8.1f} {s['max_ms']:>8.1f} {s['ik_median_ms']:>6.1f} "
              f"{s['sampled']:>8}")
    for r in rows:
        if not r["ok"]:
            print(f"failed: trial {r['trial']} fixture {r['fixture']} {r['move']}: {r['error']}")


if __name__ == "__main__":
    main()
