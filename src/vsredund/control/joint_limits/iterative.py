"""The iterative joint-limit task with activation bands (Chaumette & Marchand 2001; Marey & Chaumette 2010)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vsredund.config.arm import JointLimitsConfig
from vsredund.config.enums import JointLimitTask
from vsredund.control.joint_limits.bands import _SIGMOID_STEEPNESS, _limits
from vsredund.control.linalg import as_matrix, as_vector
from vsredund.control.secondary import TaskContext

# --------------------------------------------------------------------------------------------------------
# 2. iterative scheme with activation bands (large projection operator)
# --------------------------------------------------------------------------------------------------------


def _sigmoid(z: NDArray[np.float64] | float) -> NDArray[np.float64]:
    return np.asarray(1.0 / (1.0 + np.exp(-np.asarray(z, dtype=np.float64))))


_SIG_LO = float(_sigmoid(-_SIGMOID_STEEPNESS / 2))
_SIG_HI = float(_sigmoid(_SIGMOID_STEEPNESS / 2))


def transition(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """λ_l(x) for x = position in the critical band (0 at q_l0, 1 at q_l1), clipped to [0, 1].

    ViSP's sigmoid 1/(1 + exp(−12x + 6)), affinely rescaled to be exactly 0 at x = 0 and 1 at x = 1, so
    that the correction is continuous at the activation threshold and saturates exactly at q_l1.
    """
    xc = np.clip(x, 0.0, 1.0)
    return (_sigmoid(_SIGMOID_STEEPNESS * (xc - 0.5)) - _SIG_LO) / (_SIG_HI - _SIG_LO)


def transition_inverse(value: float) -> float:
    """x such that λ_l(x) = value, for 0 < value < 1."""
    sig = _SIG_LO + value * (_SIG_HI - _SIG_LO)
    return 0.5 + math.log(sig / (1.0 - sig)) / _SIGMOID_STEEPNESS


@dataclass(frozen=True, eq=False)
class IterativeJointLimitAvoidance:
    """Joint-limit avoidance whose gain makes the *projected* correction beat the main task.

    Sources: Chaumette & Marchand, IEEE T-RA 17(5) 2001 (g = Σ a_i E_i over the joints near a limit, the
    a_i computed so that the projected motion of those joints cancels the main task's); Marey & Chaumette
    2010 for the large projection operator, the activation/critical bands and the gain factor (1 + λ_tune)
    (ViSP ``vpServo::secondaryTaskJointLimitAvoidance``). Per iteration, with P = ctx.projector and
    u_i = the main-task velocity q̇_main_i if it points towards the limit of joint i's band, else 0:

    * target projected velocity of each band joint (rad/s)::

          t_i = −(1 + λ_tune)·λ_l(x_i)·u_i  +  recovery_gain·(q_l1_i − q_i)   [last term beyond q_l1 only]

      x_i ∈ [0, 1] is the depth into the critical band (0 at q_l0, 1 at q_l1), λ_l the rescaled ViSP
      sigmoid. At λ_l = 1/(1 + λ_tune) the joint's motion towards the limit is exactly cancelled; closer
      to the limit it is reversed (net −λ_tune·u_i away from the limit); beyond q_l1 (only reachable by
      starting there or by violating the step condition below) a proportional term pushes it back inside.
    * gains: g = Σ_i c_i E_i over band joints, with c solving the coupled rows (P g)_i = t_i (the 2001
      scheme's "cancel the projected motion"); for a single band joint this is ViSP's c_i = t_i / P_ii.
      To stay continuous when a joint enters its band, row i is blended between the decoupled equation
      P_ii c_i = t_i (weight 0 at q_l0) and the coupled one (weight 1 from the stop point on), see
      :meth:`gains`.
    * "not free" joints (P_ii < ``pivot_floor``; e.g. any joint under P_e of a full-rank 6-DOF task): the
      projector can barely move them, so nothing can be guaranteed; they get the pivot-scaled decoupled gain
      c_i = t_i·P_ii / pivot_floor² (capped): t_i / pivot_floor at the floor, vanishing with P_ii, so that a
      non-zero projector (the Panda's rank-1 P_e = aaᵀ, whose column i moves the *other* joints) is not driven
      by a huge gain; they are left out of the coupled rows so that an ill-conditioned pivot never blows up
      the other joints' gains.

    The ViSP skipped-correction bug, and what we do instead: ViSP computes b = |q̇_i| / |(P E_i)_i| and
    applies the correction only when b < 1, i.e. it *drops* the avoidance exactly when the main task moves
    the joint fast or the joint is weakly free (and divides by zero when P_ii = 0). Here the correction is
    always applied; its gain is bounded instead, by the pivot floor (|c_i| ≤ |t_i| / pivot_floor) and by
    ``max_correction_rad_s`` (|c_i| clipped), so a fast main task gets a large-but-finite correction.

    Safety guarantee (tested in tests/test_joint_limits.py). Let x* = λ_l⁻¹(1/(1+λ_tune)) (≈ 0.53 for
    λ_tune = 0.7) and q_stop = q_l0 − x*·ρρ1Δq the "stop point" (properties ``stop_min_rad``/
    ``stop_max_rad``). Integrate q ← q + dt·(q̇_main + P g) from q inside [q_l1_min, q_l1_max]. Joint i
    never goes beyond its critical threshold q_l1 if, at every step, (a) P_ii ≥ pivot_floor, (b) the
    coupled system of the free band joints is non-singular (true whenever P is symmetric and P restricted
    to those joints is positive definite, e.g. always for a single band joint, always for P = I, and for
    P = I − aaᵀ/‖a‖² iff a is not supported on those joints only: a rank n − 1 projector cannot hold all
    n joints at once, since the main task's motion along a is not in its range), (c) no gain is clipped by
    ``max_correction_rad_s``, and (d) the step is short: dt·|q̇_i| ≤ (1 − x*)·ρρ1Δq_i with q̇_i the
    commanded velocity of joint i. Proof sketch: beyond the stop point row i is exact, so
    q̇_i = u_i(1 − (1 + λ_tune)λ_l) + (q̇_main_i − u_i) points away from the limit (or is 0); before it,
    (d) keeps the step shorter than the distance from q_stop to q_l1. In continuous time (dt → 0), (a)–(c)
    alone keep the joint on the safe side of q_stop.

    Parameters: ``q_min_rad``, ``q_max_rad`` (n-vectors, rad, q_min < q_max); ``rho`` (0 < ρ < 0.5,
    default 0.1 as ViSP); ``rho1`` (0 < ρ1 < 1, default 0.3 as ViSP: the critical band is a fraction ρ1 of
    the activation band); ``lambda_tune`` (0 < λ_tune ≤ 1, default 0.7 as ViSP: how much faster than the
    main task a joint is pushed back); ``recovery_gain_per_s`` (> 0, default 1.0 1/s: pull-back beyond
    q_l1); ``pivot_floor`` (0 < ε < 1, default 1e-2: P_ii below this means "not free"); and
    ``max_correction_rad_s`` (> 0, default inf: clip on each |c_i|, before projection).
    """

    q_min_rad: NDArray[np.float64]
    q_max_rad: NDArray[np.float64]
    rho: float = JointLimitsConfig.rho  # defaults and ranges live once, on the [joint_limits] config
    rho1: float = JointLimitsConfig.rho1
    lambda_tune: float = JointLimitsConfig.lambda_tune
    recovery_gain_per_s: float = JointLimitsConfig.recovery_gain
    pivot_floor: float = JointLimitsConfig.pivot_floor
    max_correction_rad_s: float = math.inf  # no clip ([joint_limits] max_correction not given)

    @property
    def band_rho(self) -> float:
        """The activation band ρ (a fraction of each joint's range) this task declares for the run's
        ``band_iterations`` metric (vsredund.metrics): the loop reads it from the part, not from a setting."""
        return self.rho

    def __post_init__(self) -> None:
        q_min, q_max = _limits(self.q_min_rad, self.q_max_rad)
        object.__setattr__(self, "q_min_rad", q_min)
        object.__setattr__(self, "q_max_rad", q_max)
        clip = self.max_correction_rad_s
        checked = JointLimitsConfig(
            task=JointLimitTask.ITERATIVE,
            rho=self.rho,
            rho1=self.rho1,
            lambda_tune=self.lambda_tune,
            recovery_gain=self.recovery_gain_per_s,
            pivot_floor=self.pivot_floor,
            max_correction=None if clip == math.inf else clip,
        )
        object.__setattr__(self, "rho", checked.rho)
        object.__setattr__(self, "rho1", checked.rho1)
        object.__setattr__(self, "lambda_tune", checked.lambda_tune)
        object.__setattr__(self, "recovery_gain_per_s", checked.recovery_gain)
        object.__setattr__(self, "pivot_floor", checked.pivot_floor)
        object.__setattr__(
            self, "max_correction_rad_s", math.inf if checked.max_correction is None else checked.max_correction
        )

    # thresholds --------------------------------------------------------------------------------------

    @property
    def n(self) -> int:
        return int(self.q_min_rad.shape[0])

    @property
    def span_rad(self) -> NDArray[np.float64]:
        return self.q_max_rad - self.q_min_rad

    @property
    def activation_min_rad(self) -> NDArray[np.float64]:
        """q_l0_min = q_min + ρΔq."""
        return self.q_min_rad + self.rho * self.span_rad

    @property
    def activation_max_rad(self) -> NDArray[np.float64]:
        """q_l0_max = q_max − ρΔq."""
        return self.q_max_rad - self.rho * self.span_rad

    @property
    def critical_band_rad(self) -> NDArray[np.float64]:
        """Width ρ·ρ1·Δq of the critical band (between q_l0 and q_l1)."""
        return self.rho * self.rho1 * self.span_rad

    @property
    def critical_min_rad(self) -> NDArray[np.float64]:
        """q_l1_min = q_l0_min − ρρ1Δq."""
        return self.activation_min_rad - self.critical_band_rad

    @property
    def critical_max_rad(self) -> NDArray[np.float64]:
        """q_l1_max = q_l0_max + ρρ1Δq."""
        return self.activation_max_rad + self.critical_band_rad

    @property
    def stop_fraction(self) -> float:
        """x*: depth into the critical band where λ_l = 1/(1 + λ_tune), i.e. the main task is cancelled."""
        return transition_inverse(1.0 / (1.0 + self.lambda_tune))

    @property
    def stop_min_rad(self) -> NDArray[np.float64]:
        return self.activation_min_rad - self.stop_fraction * self.critical_band_rad

    @property
    def stop_max_rad(self) -> NDArray[np.float64]:
        return self.activation_max_rad + self.stop_fraction * self.critical_band_rad

    # the law -----------------------------------------------------------------------------------------

    def targets(
        self, q_rad: NDArray[np.float64], qdot_main_rad_s: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(t, λ_l, side) per joint: the desired projected correction t (rad/s), the transition weight
        λ_l ∈ [0, 1] and the side of the band (−1 lower, +1 upper, 0 outside both bands).

        Marey & Chaumette 2010 / ViSP: t = −(1 + λ_tune)·λ_l·u, u the main-task motion towards the limit
        (the sign test: a joint already moving away is left alone), plus the 2001 scheme's pull-back
        beyond q_l1, proportional to the overshoot so that it is continuous (zero) at q_l1.
        """
        band = self.critical_band_rad
        low, high = self.activation_min_rad, self.activation_max_rad
        side = np.where(q_rad < low, -1.0, np.where(q_rad > high, 1.0, 0.0))
        # depth into the critical band, in units of its width; only one side can be positive (ρ < 0.5)
        depth = np.maximum(low - q_rad, q_rad - high) / band
        lam_l = np.where(side != 0.0, transition(depth), 0.0)
        towards = np.where(side * qdot_main_rad_s > 0.0, qdot_main_rad_s, 0.0)  # continuous in q̇_main
        overshoot_rad = np.maximum(depth - 1.0, 0.0) * band  # distance beyond q_l1, ≥ 0
        t = -(1.0 + self.lambda_tune) * lam_l * towards - side * self.recovery_gain_per_s * overshoot_rad
        return t, lam_l, side

    def gains(
        self, t_rad_s: NDArray[np.float64], lam_l: NDArray[np.float64], projector: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """c (rad/s, before projection) such that (P c)_i = t_i on the rows that matter.

        Rows (Chaumette & Marchand 2001's coupled gains, blended for continuity): for free band joints F,
        with w_i = min(1, λ_l,i·(1 + λ_tune)) (0 at q_l0, 1 from the stop point on),

            w_i·(P_FF c_F)_i + (1 − w_i)·P_ii·c_i = t_i − (P_FL c_L)_i

        w = 0 is ViSP's decoupled c_i = t_i/P_ii (so a joint entering its band, where t_i = 0, changes
        nothing for the others: continuity); w = 1 cancels the cross-coupling P_ij c_j of the other joints'
        corrections, which the decoupled rule ignores and which can push joint i over its limit. The
        contribution of the not-free joints L (c_L = t_L·P_LL / pivot_floor²) is moved to the right-hand side.
        """
        n = self.n
        c = np.zeros(n)
        in_band = lam_l > 0.0
        if not np.any(in_band):
            return c
        pivots = np.diag(projector)
        free = in_band & (pivots >= self.pivot_floor)
        locked = in_band & ~free
        # Not free (P_ii below the floor, e.g. P_e = 0 for a full-rank 6-DOF main task): the projector can
        # barely move this joint, so no gain can cancel its motion. The correction is still applied (never
        # skipped) but scaled by the pivot, c_i = t_i·P_ii/ε²: equal to t_i/ε at the floor (continuous with
        # the free case) and vanishing with P_ii, so that a non-zero projector (the Panda's rank-1 P_e = aaᵀ,
        # where P·(c_i E_i) = a·a_i·c_i moves the *other* joints) is not driven by a huge t_i/ε gain.
        c[locked] = t_rad_s[locked] * np.maximum(pivots[locked], 0.0) / self.pivot_floor**2
        if np.any(free):
            idx = np.flatnonzero(free)
            p_ff = projector[np.ix_(idx, idx)]
            w = np.minimum(1.0, lam_l[idx] * (1.0 + self.lambda_tune))
            m = w[:, None] * p_ff + np.diag((1.0 - w) * pivots[idx])
            rhs = t_rad_s[idx] - projector[np.ix_(idx, np.flatnonzero(locked))] @ c[locked]
            # lstsq: the exact solution when m is non-singular (condition (b) of the guarantee); the
            # bounded minimum-norm one otherwise, rather than an exception mid-run.
            c[idx] = np.linalg.lstsq(m, rhs, rcond=None)[0]
        # Capped, never skipped (the ViSP fix, see the class docstring).
        return np.clip(c, -self.max_correction_rad_s, self.max_correction_rad_s)

    def joint_velocity(self, ctx: TaskContext) -> NDArray[np.float64]:
        """g (rad/s, before projection): zero for joints outside their activation band; the controller's
        P·g then cancels (λ_l = 1/(1+λ_tune)) or reverses the main task's motion towards a limit."""
        q = as_vector(ctx.q, "ctx.q", self.n)
        qdot_main = as_vector(ctx.qdot_main, "ctx.qdot_main", self.n)
        projector = as_matrix(ctx.projector, "ctx.projector", self.n, self.n)
        t, lam_l, _ = self.targets(q, qdot_main)
        return self.gains(t, lam_l, projector)
