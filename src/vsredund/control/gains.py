"""Gain schedules for the main task: constant λ, λ = λ0‖e‖ (Fig. 2d) and λ = λ0 β(‖e‖) (eq 30, 31)."""

from __future__ import annotations

from vsredund.config.enums import GainSchedule
from vsredund.control.switching import adaptive_gain_factor


def scheduled_gain(schedule: GainSchedule, gain0: float, error_norm: float, weight: float) -> float:
    """The gain λ of this iteration; `weight` is λ̄(‖e‖) of eq 25 (used by the β schedule only)."""
    if schedule is GainSchedule.CONSTANT:
        return gain0
    if schedule is GainSchedule.ERROR_NORM:
        return gain0 * error_norm
    return gain0 * adaptive_gain_factor(error_norm, weight)
