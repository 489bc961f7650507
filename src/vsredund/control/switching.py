"""The switching weight λ̄(‖e‖) (eq 25, 26) and the adaptive gain β(‖e‖) (eq 30). Scalars only."""

from __future__ import annotations

import math


def sigmoid(error_norm: float, e0: float, e1: float) -> float:
    """λ(‖e‖) = 1 / (1 + exp(−12 (‖e‖ − e0)/(e1 − e0) + 6))   (eq 26): λ(e0) ≈ 0.0025, λ(e1) ≈ 0.9975."""
    return 1.0 / (1.0 + math.exp(-12.0 * (error_norm - e0) / (e1 - e0) + 6.0))


# λ(e0) and λ(e1) of eq 26 do not depend on e0, e1: the argument is +6 and −6 there.
_SIGMOID_AT_E0 = 1.0 / (1.0 + math.exp(6.0))
_SIGMOID_AT_E1 = 1.0 / (1.0 + math.exp(-6.0))


def switch_weight(error_norm: float, e0: float, e1: float) -> float:
    """λ̄(‖e‖) of eq 25: 1 above e1, 0 below e0, the sigmoid of eq 26 rescaled to [0, 1] between.

    The rescaling (λ − λ0)/(λ1 − λ0) makes λ̄ exactly 0 at e0 and exactly 1 at e1, so λ̄ is
    continuous (eq 25 with eq 26 as the issue specifies).
    """
    if error_norm > e1:
        return 1.0
    if error_norm < e0:
        return 0.0
    return (sigmoid(error_norm, e0, e1) - _SIGMOID_AT_E0) / (_SIGMOID_AT_E1 - _SIGMOID_AT_E0)


def adaptive_gain_factor(error_norm: float, weight: float) -> float:
    """β(‖e‖) = 1 − λ̄ + ‖e‖·λ̄   (eq 30): ‖e‖ while P_λ = P_‖e‖, 1 once switched back to P_e."""
    return 1.0 - weight + error_norm * weight
