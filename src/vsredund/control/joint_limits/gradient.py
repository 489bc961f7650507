"""The gradient-projection joint-limit task (Liégeois 1977; Chaumette & Marchand 2001, Sec. II)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vsredund.config.arm import JointLimitsConfig
from vsredund.config.enums import JointLimitTask
from vsredund.control.joint_limits.bands import _limits, activation_thresholds
from vsredund.control.linalg import as_vector
from vsredund.control.secondary import TaskContext

# --------------------------------------------------------------------------------------------------------
# 1. gradient projection
# --------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GradientJointLimitAvoidance:
    """g = −gain·∇h(q) with the thresholded quadratic cost of the gradient-projection method.

    Cost (Chaumette & Marchand 2001, Sec. II, after Liégeois 1977), per joint i::

        δ_i = q_i − q_l0_min_i   if q_i < q_l0_min_i
              q_i − q_l0_max_i   if q_i > q_l0_max_i
              0                  otherwise
        h(q) = ½ Σ_i δ_i² / Δq_i   (rad)          ∇h_i = δ_i / Δq_i   (dimensionless)

    Why this form: h is zero in the safe interval, so the task leaves the robot alone there; δ² has zero
    slope at the thresholds, so h is C¹ and g is continuous (no velocity jump when a joint enters the band);
    dividing by Δq_i makes joints of different ranges comparable. Limitation (the reason for the iterative
    scheme): the gain is a fixed trade-off, so nothing guarantees that P·g beats the main task.

    Parameters: ``q_min_rad``, ``q_max_rad`` (n-vectors, rad, q_min < q_max); ``rho`` (0 < ρ < 0.5,
    default 0.1, the activation band as a fraction of the range); ``gain_rad_s`` (> 0, default 1.0,
    rad/s per unit of gradient: a joint at its limit, |∇h_i| = ρ, proposes ρ·gain rad/s).
    """

    q_min_rad: NDArray[np.float64]
    q_max_rad: NDArray[np.float64]
    rho: float = JointLimitsConfig.rho  # defaults and ranges live once, on the [joint_limits] config
    gain_rad_s: float = JointLimitsConfig.gain

    @property
    def band_rho(self) -> float:
        """The activation band ρ (a fraction of each joint's range) this task declares for the run's
        ``band_iterations`` metric (vsredund.metrics): the loop reads it from the part, not from a setting."""
        return self.rho

    def __post_init__(self) -> None:
        q_min, q_max = _limits(self.q_min_rad, self.q_max_rad)
        object.__setattr__(self, "q_min_rad", q_min)
        object.__setattr__(self, "q_max_rad", q_max)
        checked = JointLimitsConfig(task=JointLimitTask.GRADIENT, rho=self.rho, gain=self.gain_rad_s)
        object.__setattr__(self, "rho", checked.rho)
        object.__setattr__(self, "gain_rad_s", checked.gain)

    @property
    def n(self) -> int:
        return int(self.q_min_rad.shape[0])

    def _delta_rad(self, q_rad: object) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        q = as_vector(q_rad, "q_rad", self.n)
        low, high = activation_thresholds(self.q_min_rad, self.q_max_rad, self.rho)
        # the two bands never overlap (ρ < 0.5), so at most one of the two terms is non-zero per joint
        delta = np.minimum(q - low, 0.0) + np.maximum(q - high, 0.0)
        return delta, self.q_max_rad - self.q_min_rad

    def cost(self, q_rad: object) -> float:
        """h(q) = ½ Σ δ_i²/Δq_i (rad); zero in the safe interval."""
        delta, span = self._delta_rad(q_rad)
        return float(0.5 * np.sum(delta * delta / span))

    def gradient(self, q_rad: object) -> NDArray[np.float64]:
        """∇h(q) = δ/Δq, continuous (h is C¹), zero in the safe interval."""
        delta, span = self._delta_rad(q_rad)
        return delta / span

    def joint_velocity(self, ctx: TaskContext) -> NDArray[np.float64]:
        """g = −gain·∇h(q) (rad/s): pushes each joint in its band back towards the safe interval."""
        return -self.gain_rad_s * self.gradient(ctx.q)
