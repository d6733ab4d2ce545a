"""Adaptive Cartesian stiffness K_c(t), the law of Yang et al. 2011 the paper's skill cites.

Yang et al., "Human-like adaptation of force and impedance in stable and unstable
interactions" (IEEE T-RO 2011).

Yang's update is ``dK = Q (eps e^T - gamma K)`` with the tracking error ``eps = e_dot + kappa e``
and the forgetting factor ``gamma = alpha / (1 + beta |eps|^2)``. It is used here per TCP axis
(diagonal K), with the forgetting rate taken out of Q (so translation and rotation, whose Q
differ by 10^3, forget equally fast), forgetting toward the floor ``k_min`` instead of zero so
an idle arm keeps a usable stiffness, and K clipped to ``[k_min, k_max]``:

    K <- clip(K + dt (Q eps * e - gamma (K - k_min)), k_min, k_max).

``eps * e = e_dot e + kappa e^2`` is positive while the error grows or persists, so K rises with
tracking error, and decays back at the rate ``Q gamma`` once the error is gone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core import validate
from core.errors import ParameterError


def _six(values: object) -> np.ndarray:
    return np.broadcast_to(np.asarray(values, dtype=float), (6,)).copy()


@dataclass(frozen=True)
class AdaptiveStiffnessParams:
    """Parameters of the adaptive stiffness law; 6-vectors are (x, y, z, rx, ry, rz).

    Attributes:
        k_min: Stiffness floor ([N/m] x3, [N m/rad] x3).  # (6,)
        k_max: Stiffness ceiling, same units.  # (6,)
        gain: Adaptation gain Q per axis ([N/m^3] x3, [N m/rad^3] x3); the defaults raise K
            by about 2000 N/m per second under a persistent 5 mm error.  # (6,)
        kappa: Weight of the position error in eps = e_dot + kappa e, in [1/s].
        alpha: Forgetting rate at zero error, in [1/s].
        beta: How fast forgetting weakens with the translational error, in [s^2/m^2].
    """

    k_min: np.ndarray = field(default_factory=lambda: _six([300.0] * 3 + [30.0] * 3))
    k_max: np.ndarray = field(default_factory=lambda: _six([2000.0] * 3 + [150.0] * 3))
    gain: np.ndarray = field(default_factory=lambda: _six([8e6] * 3 + [8e3] * 3))
    kappa: float = 10.0
    alpha: float = 1.0
    beta: float = 400.0

    def __post_init__(self) -> None:
        for name in ("k_min", "k_max", "gain"):
            value = _six(getattr(self, name))
            if not np.all(np.isfinite(value)) or np.any(value < 0.0):
                raise ParameterError(f"{name} must be finite and >= 0, got {value}")
            object.__setattr__(self, name, value)
        if np.any(self.k_max < self.k_min):
            raise ParameterError(f"k_max {self.k_max} must be >= k_min {self.k_min}")
        validate.non_negative("kappa", self.kappa)
        validate.non_negative("alpha", self.alpha)
        validate.non_negative("beta", self.beta)


class AdaptiveStiffness:
    """State of the stiffness law for one arm, starting at ``k_min``."""

    def __init__(self, params: AdaptiveStiffnessParams | None = None) -> None:
        self.params = params or AdaptiveStiffnessParams()
        self._k = self.params.k_min.copy()

    @property
    def stiffness(self) -> np.ndarray:
        """The current diagonal of K_c(t) (6,)."""
        return self._k.copy()

    def reset(self, stiffness: np.ndarray | None = None) -> None:
        """Restart from ``stiffness`` (clipped into bounds) or from ``k_min``."""
        p = self.params
        k = p.k_min if stiffness is None else _six(stiffness)
        self._k = np.clip(k, p.k_min, p.k_max)

    def update(self, error: np.ndarray, error_rate: np.ndarray, dt_s: float) -> np.ndarray:
        """Advance K by one tick of ``dt_s`` [s] given the pose error e = x - x* and its rate.

        Args:
            error: Pose error ([m] x3, [rad] x3).  # (6,)
            error_rate: Its time derivative ([m/s] x3, [rad/s] x3).  # (6,)
            dt_s: Control period, in [s].

        Returns:
            The new diagonal of K (6,).
        """
        p = self.params
        eps = np.asarray(error_rate) + p.kappa * np.asarray(error)
        gamma = p.alpha / (1.0 + p.beta * float(eps[:3] @ eps[:3]))
        dk = p.gain * eps * error - gamma * (self._k - p.k_min)
        self._k = np.clip(self._k + dt_s * dk, p.k_min, p.k_max)
        return self._k.copy()
