"""The switching weight λ̄(‖e‖) (eq 25, 26) and the adaptive gain β(‖e‖) (eq 30). Scalars only.

Two variants of the weight (:class:`Switch`):

* ``PAPER``: eq 25 as written, the sigmoid of eq 26 rescaled so that λ̄(e0) = 0 and λ̄(e1) = 1 exactly.
* ``VISP``: what ViSP 3.5's ``vpServo::computeProjectionOperators`` (used by ``secondaryTask(…, true)``)
  does: the sigmoid of eq 26 *without* the rescaling, so the weight jumps from 0 to λ(e0) = 1/(1 + e⁶)
  ≈ 0.00247 at e0 and from λ(e1) ≈ 0.99753 to 1 at e1. ViSP also hard-codes e0 = 0.1, e1 = 0.7 there;
  here e0 and e1 stay those of the configuration (the paper's Fig. 1 varies e1), so reproducing a ViSP run
  takes ``switch = "visp"`` together with e0 = 0.1, e1 = 0.7 (:data:`VISP_E0`, :data:`VISP_E1`).
"""

from __future__ import annotations

import math

from vsredund.config.enums import Switch

# The thresholds ViSP 3.5 hard-codes in vpServo::computeProjectionOperators (not configurable there).
VISP_E0 = 0.1
VISP_E1 = 0.7


def sigmoid(error_norm: float, e0: float, e1: float) -> float:
    """λ(‖e‖) = 1 / (1 + exp(−12 (‖e‖ − e0)/(e1 − e0) + 6))   (eq 26): λ(e0) ≈ 0.0025, λ(e1) ≈ 0.9975."""
    return 1.0 / (1.0 + math.exp(-12.0 * (error_norm - e0) / (e1 - e0) + 6.0))


# λ(e0) and λ(e1) of eq 26 do not depend on e0, e1: the argument is +6 and −6 there (the compiled kernel
# imports them).
SIGMOID_AT_E0 = 1.0 / (1.0 + math.exp(6.0))
SIGMOID_AT_E1 = 1.0 / (1.0 + math.exp(-6.0))


def switch_weight(error_norm: float, e0: float, e1: float, switch: Switch = Switch.PAPER) -> float:
    """λ̄(‖e‖) of eq 25: 1 above e1, 0 below e0, the sigmoid of eq 26 between.

    PAPER: the rescaling (λ − λ0)/(λ1 − λ0) of eq 25 makes λ̄ exactly 0 at e0 and exactly 1 at e1, so λ̄
    is continuous. VISP: the sigmoid as is (:func:`visp_switch_weight`).
    """
    if switch is Switch.VISP:
        return visp_switch_weight(error_norm, e0, e1)
    if error_norm > e1:
        return 1.0
    if error_norm < e0:
        return 0.0
    return (sigmoid(error_norm, e0, e1) - SIGMOID_AT_E0) / (SIGMOID_AT_E1 - SIGMOID_AT_E0)


def visp_switch_weight(error_norm: float, e0: float = VISP_E0, e1: float = VISP_E1) -> float:
    """ViSP 3.5's weight of P_‖e‖: 1 above e1, 0 below e0, λ(‖e‖) of eq 26 on [e0, e1] (both ends included).

    Not rescaled, so it is discontinuous: 0 → 0.00247 at e0 and 0.99753 → 1 just above e1.
    """
    if error_norm > e1:
        return 1.0
    if error_norm < e0:
        return 0.0
    return sigmoid(error_norm, e0, e1)


def adaptive_gain_factor(error_norm: float, weight: float) -> float:
    """β(‖e‖) = 1 − λ̄ + ‖e‖·λ̄   (eq 30): ‖e‖ while P_λ = P_‖e‖, 1 once switched back to P_e."""
    return 1.0 - weight + error_norm * weight
