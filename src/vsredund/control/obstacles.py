"""Obstacle avoidance as a secondary task: the g that the projector filters (eq 1 of Marey & Chaumette 2010).

The task keeps every measured robot–obstacle distance d_i above ``d_critical`` and leaves the robot alone
while every d_i is above ``d_safe``. It is the iterative joint-limit scheme (control/joint_limits.py, after
Chaumette & Marchand 2001 and Marey & Chaumette IROS 2010) with the joint coordinate q_i replaced by the
distance d_i and the unit joint direction E_i by the distance's escape direction a_iᵀ = J_iᵀ n_i (the joint
motion that increases d_i fastest), as in the distance-based velocity dampers of Faverjon & Tournassoud
(ICRA 1987). Bands, in metres::

    d_critical ──────── stop point ─────── d_safe ─────────────── free
     (x = 1)            (x = x*)          (x = 0)
    x = (d_safe − d) / (d_safe − d_critical)      depth into the band

The distances, normals and point Jacobians are measured by the plant (MuJoCo's mj_geomDistance and
Pinocchio, see sim/mujoco/distances.py) and reach the task as a :class:`Proximity`. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vsredund.control.context import ImageMargins
from vsredund.control.joint_limits import transition, transition_inverse
from vsredund.control.linalg import as_matrix, as_vector
from vsredund.control.secondary import Proximity, TaskContext

__all__ = ["ObstacleAvoidance", "min_distance"]


def min_distance(proximity: Proximity | None) -> float | None:
    """Smallest robot–obstacle distance [m] of one measurement (None without obstacle in range)."""
    if proximity is None or proximity.distance_m.size == 0:
        return None
    return float(proximity.distance_m.min())


@dataclass(frozen=True, eq=False)
class ObstacleAvoidance:
    """g = Σ_i c_i a_iᵀ over the pairs closer than d_safe, the c_i chosen so that P·g beats the approach.

    Per iteration, with P = ctx.projector, for each pair i of the proximity:

    * u_i = a_i·q̇_main + drift_i, the rate at which the main task (and the obstacle's own motion) shrinks
      d_i; only its approaching part min(u_i, 0) is opposed (a pair already separating is left alone);
    * target rate of the correction (m/s), the joint-limit task's law on distances::

          t_i = −(1 + λ_tune)·λ_l(x_i)·min(u_i, 0)  +  recovery_gain·max(d_critical − d_i, 0)

      λ_l the rescaled ViSP sigmoid (0 at d_safe, 1 at d_critical): at λ_l = 1/(1 + λ_tune) the approach
      is exactly cancelled, closer it is reversed; below d_critical a proportional term pushes back out.
    * gains: c solves the blended rows w_i·(M c)_i + (1 − w_i)·M_ii c_i = t_i over the free pairs, with
      M = A P Aᵀ the effect of each escape direction on each distance through P and w_i =
      min(1, λ_l,i(1 + λ_tune)): decoupled (continuous) where a pair enters the band, coupled (exact) from
      the stop point on. A pair whose escape direction P barely lets through (p_i = M_ii/‖a_i‖² below
      ``pivot_floor``; e.g. every pair under P_e = 0 of a full-rank 6-DOF task) gets the pivot-scaled gain
      c_i = t_i·p_i/(pivot_floor²·‖a_i‖²): nothing can be guaranteed there, and nothing is forced.

    Safety guarantee (tests/test_obstacles.py), as for the joint-limit task: integrating
    d ← d + dt·(a·q̇ + drift) with fixed a_i and drift, a pair never goes below d_critical when at every
    step its pivot is ≥ pivot_floor, the coupled rows are non-singular (M positive definite on the free
    pairs) and dt·|ḋ_i| ≤ (1 − x*)(d_safe − d_critical), x* = λ_l⁻¹(1/(1 + λ_tune)). The other secondary
    tasks are not opposed: their projected motion is summed after this task's.

    Parameters: ``d_safe_m`` > ``d_critical_m`` > 0 (m); ``lambda_tune`` (0 < λ ≤ 1, default 0.7);
    ``recovery_gain_per_s`` (> 0, default 1.0); ``pivot_floor`` (0 < ε < 1, default 1e-2).
    """

    d_safe_m: float
    d_critical_m: float
    lambda_tune: float = 0.7
    recovery_gain_per_s: float = 1.0
    pivot_floor: float = 1e-2

    def __post_init__(self) -> None:
        d_safe, d_crit = float(self.d_safe_m), float(self.d_critical_m)
        if not (0.0 < d_crit < d_safe < np.inf):
            raise ValueError(
                f"0 < d_critical_m < d_safe_m < inf is required, got d_critical_m={self.d_critical_m!r}, "
                f"d_safe_m={self.d_safe_m!r}"
            )
        if not (0.0 < float(self.lambda_tune) <= 1.0):
            raise ValueError(f"lambda_tune must satisfy 0 < lambda_tune <= 1, got {self.lambda_tune!r}")
        if not (float(self.recovery_gain_per_s) > 0.0):
            raise ValueError(f"recovery_gain_per_s must be > 0, got {self.recovery_gain_per_s!r}")
        if not (0.0 < float(self.pivot_floor) < 1.0):
            raise ValueError(f"pivot_floor must satisfy 0 < pivot_floor < 1, got {self.pivot_floor!r}")

    @property
    def band_m(self) -> float:
        return float(self.d_safe_m - self.d_critical_m)

    @property
    def stop_fraction(self) -> float:
        """x*: depth into the band where λ_l = 1/(1 + λ_tune), i.e. the approach is cancelled."""
        return transition_inverse(1.0 / (1.0 + self.lambda_tune))

    @property
    def stop_distance_m(self) -> float:
        return float(self.d_safe_m - self.stop_fraction * self.band_m)

    def targets(
        self, distance_m: NDArray[np.float64], approach_m_s: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(t, λ_l) per pair: the desired rate of the correction t [m/s] and the transition weight λ_l ∈ [0, 1].

        ``approach_m_s`` is u_i = a_i·q̇_main + drift_i (negative: approaching)."""
        depth = (self.d_safe_m - distance_m) / self.band_m
        lam_l = np.where(depth > 0.0, transition(depth), 0.0)
        towards = np.minimum(approach_m_s, 0.0)  # continuous in u
        t = -(1.0 + self.lambda_tune) * lam_l * towards
        t = t + self.recovery_gain_per_s * np.maximum(self.d_critical_m - distance_m, 0.0)
        return t, lam_l

    def joint_velocity(self, ctx: TaskContext) -> NDArray[np.float64]:
        """g [rad/s, before projection]: zero while every pair is farther than d_safe."""
        return self.velocity_for(ctx.proximity, ctx)

    def velocity_for(self, prox: Proximity | ImageMargins | None, ctx: TaskContext) -> NDArray[np.float64]:
        """g for the distances of ``prox`` (robot–obstacle distances [m], or the occlusion task's image margins
        [px], control/occlusion.py: the bands are in the unit of what they guard)."""
        qdot_main = as_vector(ctx.qdot_main, "ctx.qdot_main")
        n = qdot_main.shape[0]
        g = np.zeros(n)
        if prox is None:
            return g
        if isinstance(prox, ImageMargins):
            where, values, rows, own = "occlusion", prox.margin_px, prox.margin_jacobian, prox.drift_px_s
            names = ("margin_px", "margin_jacobian", "drift_px_s")
        else:
            where, values, rows, own = "proximity", prox.distance_m, prox.distance_jacobian, prox.drift_m_s
            names = ("distance_m", "distance_jacobian", "drift_m_s")
        if values.size == 0:
            return g
        m = values.shape[0]
        d = as_vector(values, f"{where}.{names[0]}")
        A = as_matrix(rows, f"{where}.{names[1]}", m, n)
        drift = as_vector(own, f"{where}.{names[2]}", m)
        P = as_matrix(ctx.projector, "ctx.projector", n, n)
        t, lam_l = self.targets(d, A @ qdot_main + drift)
        norms2 = np.einsum("ij,ij->i", A, A)
        active = (lam_l > 0.0) | (t > 0.0)
        active &= norms2 > 0.0  # a geom that no joint moves (the base) cannot be helped
        if not np.any(active):
            return g
        idx = np.flatnonzero(active)
        A_a = A[idx]
        M = A_a @ P @ A_a.T  # effect of escape direction j on ḋ_i through P
        pivots = np.diag(M) / norms2[idx]
        free = pivots >= self.pivot_floor
        c = np.zeros(idx.size)
        # not free: pivot-scaled, equal to the decoupled t_i/M_ii at the floor and vanishing with p_i
        locked = ~free
        c[locked] = t[idx][locked] * np.maximum(pivots[locked], 0.0) / (self.pivot_floor**2 * norms2[idx][locked])
        if np.any(free):
            f = np.flatnonzero(free)
            w = np.minimum(1.0, lam_l[idx][f] * (1.0 + self.lambda_tune))
            w = np.where(d[idx][f] < self.d_critical_m, 1.0, w)
            m_ff = M[np.ix_(f, f)]
            rows = w[:, None] * m_ff + np.diag((1.0 - w) * np.diag(m_ff))
            rhs = t[idx][f] - M[np.ix_(f, np.flatnonzero(locked))] @ c[locked]
            # lstsq: exact when the rows are non-singular (the guarantee's condition), bounded otherwise
            c[f] = np.linalg.lstsq(rows, rhs, rcond=None)[0]
        return A_a.T @ c
