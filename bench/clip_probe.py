"""Probe a bare clip with mocap hands: push-in force profile, pull-out force and real-time factors.

Usage: python bench/clip_probe.py [--json] [--speed M_S] [--push M] [--profile]

Prints (or with --json emits) the push-in peak force next to the quasi-static lip model, how
long after the peak the force stays above 5 N, the force at the back wall, the pull-out force,
and the real-time factor (simulated over CPU seconds of this process, which on a shared machine is
closer to one free core than wall time) of the rig with clip contact at the fine step (0.3 m and
1 m cables) and of a 1 m cable in free motion at the coarse step under the contact-phase policy.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from core.sim.cable import CableParams
from core.sim.clip import ClipParams
from core.sim.clip_rig import build_clip_rig
from core.sim.contact import ContactPhase

SHORT_CABLE = CableParams(length_m=0.3, n_segments=12)


def push_in(speed_m_s: float, push_m: float, cable: CableParams = SHORT_CABLE) -> dict:
    """Motion-only push along -u; force profile and timing."""
    rig = build_clip_rig(cable, ClipParams())
    u = rig.clip.opening_world
    profile, wall = [], 0.0
    while rig.data.time < push_m / speed_m_s:
        rig.move_hands(-u * speed_m_s * rig.data.time)
        t0 = time.process_time()
        mujoco.mj_step(rig.model, rig.data)
        wall += time.process_time() - t0
        profile.append((rig.data.time, rig.centre_clip()[0], rig.force_u_N(), rig.state()))
    t, x, f, state = zip(*profile, strict=True)
    f = np.array(f)
    peak = int(np.argmax(np.where(np.array(state) == "empty", f, -np.inf)))
    after = np.flatnonzero((np.arange(len(f)) > peak) & (f < 5.0))
    return {
        "peak_N": float(f[peak]),
        "snap_model_N": ClipParams().snap_force_N,
        "below_5N_after_peak_ms": float((t[after[0]] - t[peak]) * 1e3) if after.size else None,
        "back_wall_N": float(f[-1]),
        "final_state": state[-1],
        "rtf_clip": rig.data.time / wall,
        "profile": [(ti, xi, fi) for ti, xi, fi, _ in profile[::40]],
    }


def pull_out(rate_N_s: float = 20.0) -> float:
    """Seat the cable, release it, then pull beside the clip along +u with a rising force."""
    rig = build_clip_rig(SHORT_CABLE, ClipParams())
    u = rig.clip.opening_world
    while rig.data.time < 0.5:
        rig.move_hands(-u * min(0.05 * rig.data.time, 0.025))
        mujoco.mj_step(rig.model, rig.data)
    rig.release()
    t0 = rig.data.time
    while rig.data.time < t0 + 0.3:
        mujoco.mj_step(rig.model, rig.data)
    beside = [rig.model.body(f"{rig.cable.flex_name}_{i}").id for i in (5, 7)]
    t0 = rig.data.time
    while rig.state() == "seated":
        force = rate_N_s * (rig.data.time - t0)
        rig.data.xfrc_applied[beside, :3] = 0.5 * force * u
        mujoco.mj_step(rig.model, rig.data)
    return force


def free_motion(seconds: float = 2.0) -> dict:
    """A 1 m cable waved by both hands far from the clip, under the contact-phase policy."""
    rig = build_clip_rig(CableParams(), ClipParams(), timestep_s=1e-3, standoff_m=0.15)
    phase = ContactPhase(rig.cable, [rig.clip])
    wall, fine_steps, steps = 0.0, 0, 0
    while rig.data.time < seconds:
        w = 2 * np.pi * rig.data.time
        rig.move_hands(np.array([0.05 * np.sin(w), 0.0, 0.05 + 0.05 * np.sin(2 * w)]))
        t0 = time.process_time()
        fine_steps += phase.update(rig.model, rig.data)
        mujoco.mj_step(rig.model, rig.data)
        wall += time.process_time() - t0
        steps += 1
    return {"rtf_free": rig.data.time / wall, "fine_fraction": fine_steps / steps,
            "dof": int(rig.model.nv)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--speed", type=float, default=0.05, help="push speed in m/s [0.05]")
    ap.add_argument("--push", type=float, default=0.04, help="hand travel in m [0.04]")
    ap.add_argument("--profile", action="store_true", help="print the force profile too")
    args = ap.parse_args()
    push = push_in(args.speed, args.push)
    profile = push.pop("profile")
    long_push = push_in(args.speed, args.push, CableParams())
    result = {**push, "rtf_clip_1m": long_push["rtf_clip"], "peak_1m_N": long_push["peak_N"],
              "pull_out_N": pull_out(), **free_motion()}
    if args.json:
        print(json.dumps(result))
        return
    if args.profile:
        print(f"{'t [s]':>7} {'cable x [mm]':>12} {'F_u [N]':>8}")
        for t, x, f in profile:
            print(f"{t:7.3f} {x * 1e3:12.2f} {f:8.3f}")
    for key, value in result.items():
        print(f"{key:>24}: {value:.4g}" if isinstance(value, float) else f"{key:>24}: {value}")


if __name__ == "__main__":
    main()
