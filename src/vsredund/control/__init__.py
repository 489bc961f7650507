"""The paper's control laws and projectors, pure numpy (no simulator, renderer or logger imports)."""

from vsredund.control.context import Context, Sensing
from vsredund.control.controller import ControllerConfig, ControlStep, Law, Projector, RedundancyController
from vsredund.control.gains import GainSchedule, scheduled_gain
from vsredund.control.laws import blend_law, classic_law, norm_law
from vsredund.control.linalg import PINV_RCOND, pinv
from vsredund.control.projectors import (
    KERNEL_RTOL,
    DenseProjector,
    Projection,
    ProjectorTerms,
    classic_projector,
    norm_jacobian,
    norm_jacobian_pinv,
    norm_projector,
    switched_projector,
)
from vsredund.control.secondary import (
    ConstantJointVelocity,
    ConstantTwist,
    SecondaryTask,
    TaskContext,
    combined_velocity,
)
from vsredund.control.switching import Switch, adaptive_gain_factor, sigmoid, switch_weight, visp_switch_weight

__all__ = [
    "KERNEL_RTOL",
    "PINV_RCOND",
    "ConstantJointVelocity",
    "ConstantTwist",
    "Context",
    "ControlStep",
    "ControllerConfig",
    "DenseProjector",
    "GainSchedule",
    "Law",
    "Projection",
    "Projector",
    "ProjectorTerms",
    "RedundancyController",
    "SecondaryTask",
    "Sensing",
    "Switch",
    "TaskContext",
    "adaptive_gain_factor",
    "blend_law",
    "classic_law",
    "classic_projector",
    "combined_velocity",
    "norm_jacobian",
    "norm_jacobian_pinv",
    "norm_law",
    "norm_projector",
    "pinv",
    "scheduled_gain",
    "sigmoid",
    "switch_weight",
    "switched_projector",
    "visp_switch_weight",
]
