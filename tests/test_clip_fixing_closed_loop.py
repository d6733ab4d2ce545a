"""Clip fixing in closed loop on a 1-D snap-fit clip: one contact stage, the baseline's wall."""

import numpy as np
import pytest
from clip_task import EXACT, TASK, U, X

from core.skills import (
    ArmCommand,
    ArmCommands,
    ClipFixingParams,
    Measurement,
    contact_stages,
    start_clip_fixing,
    start_motion_only,
)

DT = 1e-3


# ---- closed loop on a 1-D snap-fit clip -------------------------------------------------------


class SnapClip:
    """Clip reaction along +u vs cable depth s along -u: lips, snap, seat and back wall.

    The lips resist up to 8 N at 4 mm, snap through their apex at 4.2 mm (beyond it they pull the
    cable in), the cable sits freely from 5 mm, and the back wall 2 cm behind the entry is stiff.
    """

    APEX_M = 0.0042
    WALL_M = 0.02

    def force_N(self, s: float) -> float:
        lips = np.interp(
            s, [0.0, 0.004, self.APEX_M, 0.0043, 0.005], [0, 8.0, 0, -3.0, 0], left=0.0, right=0.0
        )
        return float(lips) + 20000.0 * max(s - self.WALL_M, 0.0)


class ImpedanceCell:
    """The leader as a 2-D impedance-controlled mass (along x' and -u) holding a taut cable.

    Targets integrate the commanded velocity, the feed-forward force adds to the spring-damper,
    ``hold`` freezes the target at the current position. The cable has 1 mm slack and 5 kN/m
    stiffness; the soft x' axis lets the stretching force tension it.
    """

    def __init__(self, noise_N: float = 0.0, seed: int = 0):
        self.clip = SnapClip()
        self.mass, self.k_u, self.k_x = 2.0, 2000.0, 300.0
        self.d_u, self.d_x = 2 * np.sqrt(self.k_u * self.mass), 2 * np.sqrt(self.k_x * self.mass)
        self.k = 0
        self.s = self.s_target = -0.01  # 1 cm above the entry
        self.p = self.p_target = 0.0
        self.vs = self.vp = 0.0
        self.noise_N, self.rng = noise_N, np.random.default_rng(seed)
        self.depths, self.clip_forces = [], []

    def tension_N(self):
        return 5000.0 * max(self.p - 0.001, 0.0)

    def measure(self):
        f = -self.tension_N() * X + self.clip.force_N(self.s) * U
        if self.noise_N:
            f = f + self.rng.normal(0.0, self.noise_N, 3)
        return Measurement(self.k * DT, TASK.entry_world + (0.1 + self.p) * X - self.s * U, f)

    def apply(self, commands):
        cmd = commands.leader
        if cmd.hold:
            self.s_target, self.p_target = self.s, self.p
        self.s_target += float(cmd.velocity_world @ -U) * DT
        self.p_target += float(cmd.velocity_world @ X) * DT
        a_s = (
            self.k_u * (self.s_target - self.s)
            - self.d_u * self.vs
            + float(cmd.force_world_N @ -U)
            - self.clip.force_N(self.s)
        ) / self.mass
        a_p = (
            self.k_x * (self.p_target - self.p)
            - self.d_x * self.vp
            + float(cmd.force_world_N @ X)
            - self.tension_N()
        ) / self.mass
        self.vs += a_s * DT
        self.s += self.vs * DT
        self.vp += a_p * DT
        self.p += self.vp * DT
        self.k += 1
        self.depths.append(self.s)
        self.clip_forces.append(self.clip.force_N(self.s))

    def settle(self, ticks: int = 500):
        hold = ArmCommands(ArmCommand.holding(), ArmCommand.holding())
        for _ in range(ticks):
            self.apply(hold)

    @property
    def seated(self):
        return SnapClip.APEX_M < self.s < SnapClip.WALL_M

    @property
    def hit_back_wall(self):
        return max(self.depths) > SnapClip.WALL_M


@pytest.mark.parametrize("params", [ClipFixingParams(), EXACT], ids=["default", "exact"])
def test_contact_aware_seats_the_cable_with_one_contact_stage(params):
    cell = ImpedanceCell()
    runner = start_clip_fixing(TASK, params)
    assert runner.run(cell)
    cell.settle()
    assert cell.seated and not cell.hit_back_wall
    assert contact_stages(runner.trace.f_u_N, params.F_c_N) == 1
    assert contact_stages(cell.clip_forces, params.F_c_N) == 1
    assert [t.target for t in runner.transitions] == [
        "stretch",
        "establish_contact",
        "push_in",
        "success",
    ]
    # x_c is where f_u first exceeded F_c: the lips' ramp crosses 5 N at 2.5 mm.
    assert TASK.depth(runner.marks["x_c"]) == pytest.approx(0.0025, abs=2e-4)
    assert max(cell.clip_forces) < 8.0 + 1e-9


def test_motion_only_hits_the_back_wall():
    aware, blind = ImpedanceCell(), ImpedanceCell()
    start_clip_fixing(TASK).run(aware)
    runner = start_motion_only(TASK)
    assert runner.run(blind)  # the motion completes ...
    assert blind.hit_back_wall  # ... into the back wall: a second rise of force
    assert contact_stages(runner.trace.f_u_N, 5.0) == 2
    assert contact_stages(blind.clip_forces, 5.0) == 2
    assert max(blind.clip_forces) > max(aware.clip_forces) + 5.0


@pytest.mark.slow
def test_noisy_force_needs_the_debounce():
    """With sigma = 0.5 N noise the defaults seat every run; the plain thresholds do not."""
    seated_default, seated_exact = [], []
    for seed in range(8):
        for params, seated in ((ClipFixingParams(), seated_default), (EXACT, seated_exact)):
            cell = ImpedanceCell(noise_N=0.5, seed=seed)
            runner = start_clip_fixing(TASK, params)
            assert runner.run(cell)
            cell.settle()
            seated.append(cell.seated and not cell.hit_back_wall)
            if params is not EXACT:
                assert contact_stages(cell.clip_forces, 5.0) == 1
                assert contact_stages(runner.trace.f_u_N, 5.0, 1.0, 10) == 1
    assert all(seated_default)
    assert not any(seated_exact)  # noise near F_c fakes contact, then its loss
