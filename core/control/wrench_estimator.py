"""External wrench at the flange, estimated as the real Panda does: from joint torques and a model.

Only what a real robot has is used: measured q and qd, the measured joint torque (the applied
motor torque plus configurable sensor noise) and the Pinocchio model. A generalized-momentum
observer (De Luca et al. 2005) turns them into the external joint torque without differentiating
qd: with ``p = M qd`` and ``p_dot = tau + C^T qd - G - D qd + tau_ext``, the residual

    r = K_O ( p - p(0) - integral(tau + M_dot qd - nle - D qd + r) dt )

follows ``tau_ext`` through a first-order lag of bandwidth K_O (``C^T qd - G = M_dot qd - nle``;
M_dot qd is integrated as the change of M over the tick times the mean qd). The flange wrench is
``F = pinv(J_flange^T) r``, optionally low-pass filtered. Signs: F is the wrench the environment
exerts *on* the robot, at the flange origin, in board axes (force [N], torque [N m]).

The arithmetic of a tick is compiled (:func:`core.control.kernels.momentum_observer_step`,
:func:`core.control.kernels.flange_wrench_step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core import validate
from core.control import kernels, tick_layout
from core.control.robot_model import ARM_DOF, PANDA_DOF, ArmDynamics

_NO_NOISE = np.empty(0)
_NO_NOISE.setflags(write=False)


@dataclass(frozen=True)
class EstimatorParams:
    """Options of the wrench estimator.

    Attributes:
        observer_gain: Bandwidth K_O of the momentum observer, in [1/s].
        torque_noise_Nm: Standard deviation of the joint torque sensor noise, in [N m].
        cutoff_hz: Corner of the first-order low-pass on the wrench, in [Hz] (0: none).
        seed: Seed of the noise generator.
    """

    observer_gain: float = 100.0
    torque_noise_Nm: float = 0.0
    cutoff_hz: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        validate.positive("observer_gain", self.observer_gain)
        validate.non_negative("torque_noise_Nm", self.torque_noise_Nm)
        validate.non_negative("cutoff_hz", self.cutoff_hz)


class MomentumObserver:
    """Generalized-momentum observer of the external joint torque of the 7 arm joints."""

    def __init__(self, gain: float) -> None:
        self.gain = validate.positive("observer gain", gain)
        #: All the observer's state in one array (the cell's fused sensing kernel advances it,
        #: :mod:`core.control.tick_layout`); the properties below are views of it, made on
        #: each read so that a copy of the observer has them of its own copy.
        self.state = np.zeros(tick_layout.OBSERVER_SIZE)

    def _field(self, start: int, size: int) -> np.ndarray:
        return self.state[start:start + size]

    @property
    def residual(self) -> np.ndarray:
        """The latest tau_ext estimate (7,), in [N m] (a view of the state)."""
        return self._field(tick_layout.O_RESIDUAL, ARM_DOF)

    @property
    def _p0(self) -> np.ndarray:
        return self._field(tick_layout.O_P0, ARM_DOF)

    @property
    def _integral(self) -> np.ndarray:
        return self._field(tick_layout.O_INTEGRAL, ARM_DOF)

    @property
    def _M_prev(self) -> np.ndarray:
        """The last tick's arm rows of M (7, 9); with nle + D qd (7,) and all 9 qd below."""
        return self._field(tick_layout.O_M_PREV, ARM_DOF * PANDA_DOF).reshape(ARM_DOF, PANDA_DOF)

    @property
    def _known_prev(self) -> np.ndarray:
        return self._field(tick_layout.O_KNOWN_PREV, ARM_DOF)

    @property
    def _dq_prev(self) -> np.ndarray:
        return self._field(tick_layout.O_DQ_PREV, PANDA_DOF)

    @property
    def _started(self) -> bool:
        """Whether a first tick has set p(0)."""
        return bool(self.state[tick_layout.O_STARTED])

    def update(
        self, dyn: ArmDynamics, dq_full: np.ndarray, tau: np.ndarray, dt_s: float
    ) -> np.ndarray:
        """Advance by one tick and return tau_ext (7,) in [N m].

        Args:
            dyn: Model terms at the new state.
            dq_full: All 9 joint velocities (fingers ride in the arm's momentum).  # (9,)
            tau: Joint torque measured over the tick that just ended, in [N m].  # (7,)
            dt_s: Length of that tick, in [s].
        """
        kernels.momentum_observer_step(
            dyn.M_rows, np.asarray(dq_full, dtype=float), dyn.nle, dyn.damping_torque,
            np.asarray(tau, dtype=float), float(self.gain), float(dt_s), self._started,
            self._p0, self._integral, self.residual, self._M_prev, self._known_prev,
            self._dq_prev,
        )
        self.state[tick_layout.O_STARTED] = 1.0
        return self.residual.copy()


class WrenchEstimator:
    """Flange wrench of one arm from its momentum observer, with sensor noise and low-pass.

    Args:
        params: Observer bandwidth, noise and filter options.
        dt_s: Control period the estimator is updated at, in [s].
    """

    def __init__(self, params: EstimatorParams, dt_s: float) -> None:
        self.params = params
        self.dt_s = validate.positive("dt_s", dt_s)
        self.observer = MomentumObserver(params.observer_gain)
        self._rng = np.random.default_rng(params.seed)
        #: The filtered wrench, updated in place (by :meth:`update` or the cell's fused kernel).
        self.filtered = np.zeros(6)
        self._wrench = self.filtered
        #: Low-pass factor per tick (1: no filter).
        self.alpha = (
            1.0 - math.exp(-2.0 * math.pi * params.cutoff_hz * dt_s) if params.cutoff_hz else 1.0
        )

    @property
    def wrench(self) -> np.ndarray:
        """The latest estimate (6,) of the external wrench on the flange ([N], [N m])."""
        return self._wrench.copy()

    def torque_noise(self) -> np.ndarray:
        """This tick's torque sensor noise (7,) [N m], drawn as :meth:`update` draws it.

        An empty array when the sensor has no noise (the fused kernel then adds none).
        """
        if not self.params.torque_noise_Nm:
            return _NO_NOISE
        return self._rng.normal(scale=self.params.torque_noise_Nm, size=ARM_DOF)

    def update(
        self, dyn: ArmDynamics, dq_full: np.ndarray, tau_applied: np.ndarray
    ) -> np.ndarray:
        """One tick: measure torques, run the observer, map to the flange, filter.

        Args:
            dyn: Model terms at the new state.
            dq_full: All 9 joint velocities, in [rad/s, m/s].  # (9,)
            tau_applied: Motor torques applied over the last tick, in [N m].  # (7,)

        Returns:
            The external wrench (6,) on the flange, board axes.
        """
        tau_measured = np.asarray(tau_applied, dtype=float)
        if self.params.torque_noise_Nm:
            tau_measured = tau_measured + self.torque_noise()
        dq_full = np.asarray(dq_full, dtype=float)  # the observer copies what it keeps
        tau_ext = self.observer.update(dyn, dq_full, tau_measured, self.dt_s)
        # pinv(J^T) tau = (J J^T)^-1 J tau for the full-rank 6 x 7 Jacobian, without an SVD.
        if not kernels.flange_wrench_step(dyn.J_flange, tau_ext, self.alpha, self._wrench):
            raise np.linalg.LinAlgError("singular flange Jacobian")
        return self._wrench.copy()
