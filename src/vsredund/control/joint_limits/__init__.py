"""Joint-limit avoidance as secondary tasks (the g that the projector filters, eq 1 of Marey & Chaumette 2010).

Two tasks implement :class:`vsredund.control.secondary.SecondaryTask`:

* :class:`GradientJointLimitAvoidance`: the gradient-projection method of the classical redundancy
  literature (Liégeois 1977), with the thresholded cost recalled in Chaumette & Marchand, IEEE T-RA 17(5),
  2001, Sec. II: a cost that is zero in the safe interval and quadratic near the limits, g = −κ ∇h(q).
* :class:`IterativeJointLimitAvoidance`: the iterative scheme of Chaumette & Marchand (2001) in the
  activation-band form used with the large projection operator (Marey & Chaumette, "New strategies for
  avoiding robot joint limits: application to visual servoing using a large projection operator", IROS
  2010; ViSP's ``vpServo::secondaryTaskJointLimitAvoidance``). Its gain is chosen so that the *projected*
  correction P·g cancels the main task's motion of a joint towards its limit.

Thresholds, for each joint i with range Δq_i = q_max_i − q_min_i (ViSP's names)::

    q_min ── q_l1_min ──── q_l0_min ───────── safe ───────── q_l0_max ──── q_l1_max ── q_max
            (critical)   (activation)                      (activation)   (critical)
    q_l0_min = q_min + ρΔq,       q_l0_max = q_max − ρΔq        (activation band: width ρΔq)
    q_l1_min = q_l0_min − ρρ1Δq,  q_l1_max = q_l0_max + ρρ1Δq   (critical band: a fraction ρ1 of it)

Plus two helpers for metrics: :func:`band_occupancy` and :func:`joint_margin`. Pure numpy.
"""

from vsredund.control.joint_limits.bands import activation_thresholds, band_occupancy, joint_margin
from vsredund.control.joint_limits.gradient import GradientJointLimitAvoidance
from vsredund.control.joint_limits.iterative import (
    IterativeJointLimitAvoidance,
    transition,
    transition_inverse,
)

__all__ = [
    "GradientJointLimitAvoidance",
    "IterativeJointLimitAvoidance",
    "activation_thresholds",
    "band_occupancy",
    "joint_margin",
    "transition",
    "transition_inverse",
]
