"""The work cell's rates, gains and sensing options (:class:`CellConfig`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core import validate
from core.control.adaptive_stiffness import AdaptiveStiffnessParams
from core.control.impedance import ImpedanceGains
from core.control.wrench_estimator import EstimatorParams
from core.errors import ParameterError


def _default_stiffness() -> np.ndarray:
    return np.array([1000.0, 1000.0, 1000.0, 60.0, 60.0, 60.0])


@dataclass(frozen=True)
class CellConfig:
    """Rates, gains and sensing options of a :class:`Cell`.

    Attributes:
        control_dt_s: Control period, in [s].
        physics_dt_s: Physics step in free motion, in [s]; divides the control period.
        fine_dt_s: Physics step while the cable is near a clip, in [s].
        clip_zone_m: Clearance between the cable and a clip's bounding box below which the fine
            step starts, in [m]; it ends again 1 cm farther out.
        stiffness: Default fixed Cartesian stiffness ([N/m] x3, [N m/rad] x3).  # (6,)
        gains: Damping ratio and posture gains of the impedance law.
        adaptive: Parameters of the adaptive stiffness law.
        estimator: Wrench observer, noise and filter options.
        home_tcp: Home TCP positions (3,) per arm, board frame, in [m].
        max_speed: Joint or vertex speed regarded as divergence, in [rad/s] or [m/s].
        twist_max_speed: The same for the cable's twist joints, in [rad/s] (None: ``max_speed``).
            An element's spin about its own axis has ~1e-9 kg m^2 of inertia: fast spin there
            holds microjoules and says little about the state; a routing cell relaxes it.
    """

    control_dt_s: float = 2e-3
    physics_dt_s: float = 2e-3
    fine_dt_s: float = 5e-4
    clip_zone_m: float = 0.01
    stiffness: np.ndarray = field(default_factory=_default_stiffness)
    gains: ImpedanceGains = field(default_factory=ImpedanceGains)
    adaptive: AdaptiveStiffnessParams = field(default_factory=AdaptiveStiffnessParams)
    estimator: EstimatorParams = field(default_factory=EstimatorParams)
    home_tcp: dict[str, tuple[float, float, float]] | None = None
    max_speed: float = 50.0
    twist_max_speed: float | None = None

    def __post_init__(self) -> None:
        validate.positive("control_dt_s", self.control_dt_s)
        for name in ("physics_dt_s", "fine_dt_s"):
            dt = validate.positive(name, getattr(self, name))
            ratio = self.control_dt_s / dt
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ParameterError(
                    f"{name} ({dt:g} s) must divide control_dt_s ({self.control_dt_s:g} s)"
                )
        validate.non_negative("clip_zone_m", self.clip_zone_m)
        validate.positive("max_speed", self.max_speed)
        if self.twist_max_speed is not None:
            validate.positive("twist_max_speed", self.twist_max_speed)
