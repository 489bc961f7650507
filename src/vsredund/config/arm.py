"""The sections that only apply to arm plants: ``[robot]`` (start, mode), ``[vision]`` (where the features
come from, image corruption) and ``[joint_limits]`` (the joint-limit avoidance task)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from vsredund.config.enums import Antialiasing, DesiredSource, FeatureSource, JointLimitTask, RobotMode
from vsredund.config.fields import NON_NEGATIVE, POSITIVE, ConfigError, Range, Section, setting

__all__ = ["JointLimitsConfig", "RobotConfig", "VisionConfig"]


@dataclass(frozen=True)
class RobotConfig(Section):
    TABLE = "robot"
    seed: tuple[float, ...] | None = setting(
        None, "arms: IK seed for the start configuration (default: the model's home)", unit="rad"
    )
    start_joints: tuple[float, ...] | None = setting(
        None, "arms: start configuration instead of IK from [camera] start", unit="rad"
    )
    mode: RobotMode = setting(RobotMode.KINEMATIC, "arms: integrate q exactly, or MuJoCo physics with velocity servos")
    gravity_compensation: bool | None = setting(
        None,
        "dynamic mode: Pinocchio's gravity torque g(q) fed forward to the joint servos (default true); "
        "false lets the servos carry the arm's weight",
    )

    def check(self) -> None:
        if self.seed is not None and self.start_joints is not None:
            raise ConfigError("[robot] give either seed (IK from [camera] start) or start_joints, not both")
        if self.gravity_compensation is not None and self.mode is not RobotMode.DYNAMIC:
            raise ConfigError(
                "[robot] gravity_compensation only acts in mode = 'dynamic' (the kinematic mode has no forces)"
            )

    @property
    def gravity_compensated(self) -> bool:
        """On unless the file says false: a real arm's controller compensates gravity."""
        return self.gravity_compensation is not False


@dataclass(frozen=True)
class VisionConfig(Section):
    TABLE = "vision"
    features: FeatureSource = setting(
        FeatureSource.RENDERED, "arms: features from the rendered wrist image (OpenCV corners) or the projection"
    )
    desired: DesiredSource = setting(
        DesiredSource.ANALYTIC, "s*: projection of [camera] goal, or taught: detected in the image rendered at the goal"
    )
    # The noise is added to the 8-bit image, so its unit is grey levels; it was once misnamed noise_px_std.
    RENAMED: ClassVar[Mapping[str, str]] = {
        "noise_px_std": "noise_grey_std (the noise is in grey levels 0-255, not pixels)"
    }
    noise_grey_std: float = setting(
        0.0, "rendered: Gaussian noise added to every pixel", unit="grey levels (0-255)", valid=NON_NEGATIVE
    )
    blur_px: float = setting(0.0, "rendered: Gaussian blur sigma", unit="px", valid=NON_NEGATIVE)
    occluder_at_s: float | None = setting(
        None,
        "rendered: time at which an occluder enters the line of sight to a corner",
        key="occluder_at",
        unit="s",
        valid=NON_NEGATIVE,
    )
    antialiasing: Antialiasing = setting(
        Antialiasing.MSAA,
        "rendered: 4x multisampling (accurate), 2x2 supersampling (faster, coarser on axis-aligned edges), none",
    )


@dataclass(frozen=True)
class JointLimitsConfig(Section):
    """Joint-limit avoidance (arms), a secondary task summed with the others before projection:
    q̇ = q̇_main + P·(g_twist + g_joint + g_limits)."""

    TABLE = "joint_limits"
    task: JointLimitTask = setting(
        None, "iterative (Marey & Chaumette 2010, bands) or gradient (Liegeois)", required=True
    )
    rho: float = setting(0.1, "activation band, fraction of each joint's range", valid=Range(0.0, 0.5))
    rho1: float = setting(0.3, "iterative: critical band, fraction of the activation band", valid=Range(0.0, 1.0))
    lambda_tune: float = setting(0.7, "iterative: push-back speed factor", valid=Range(0.0, 1.0, high_included=True))
    recovery_gain: float = setting(
        1.0, "iterative: pull-back gain beyond the critical band", unit="1/s", valid=POSITIVE
    )
    pivot_floor: float = setting(1e-2, "iterative: P_ii below this means the joint is not free", valid=Range(0.0, 1.0))
    max_correction: float | None = setting(
        None, "iterative: clip on each gain before projection", unit="rad/s", valid=POSITIVE
    )
    gain: float = setting(1.0, "gradient: g = -gain * grad h", unit="rad/s", valid=POSITIVE)

    def check(self) -> None:
        # each key acts for one task only: a key of the other task would be accepted and ignored
        iterative_only = ("rho1", "lambda_tune", "recovery_gain", "pivot_floor", "max_correction")
        others = ("gain",) if self.task is JointLimitTask.ITERATIVE else iterative_only
        for key in others:
            if not self.is_default(key):
                other = "gradient" if self.task is JointLimitTask.ITERATIVE else "iterative"
                self.fail(key, f"only applies to task = {other!r}, not {self.task.value!r}")
