"""The sections of a scene's extra geometry and of the tasks that avoid it (arms only): ``[[obstacles]]`` with
``[obstacle_avoidance]``, and ``[occluder]`` with ``[occlusion_avoidance]``."""

from __future__ import annotations

from dataclasses import dataclass

from vsredund.config.enums import ObstacleShape
from vsredund.config.fields import NON_NEGATIVE, POSITIVE, Range, Section, Vec6, setting

__all__ = ["ObstacleAvoidanceConfig", "ObstacleConfig", "OccluderConfig", "OcclusionAvoidanceConfig"]


_SIZES = {
    ObstacleShape.SPHERE: "[radius]",
    ObstacleShape.BOX: "[hx, hy, hz]",
    ObstacleShape.CAPSULE: "[radius, half_length]",
}


@dataclass(frozen=True)
class ObstacleConfig(Section):
    """One obstacle (arms): a MuJoCo geom in the world, static or translating at a constant velocity."""

    TABLE = "obstacles"
    shape: ObstacleShape = setting(None, "geom type: sphere, box or capsule (axis along its z)", required=True)
    size: tuple[float, ...] = setting(
        None, "sphere [radius], box [hx, hy, hz] half-sizes, capsule [radius, half_length]", unit="m", required=True
    )
    pose: Vec6 = setting(None, "pose in the world frame at t = 0", unit="m, deg", required=True)
    velocity: tuple[float, ...] | None = setting(
        None, "moving obstacle: constant translation velocity in the world frame (3 numbers)", unit="m/s"
    )

    def check(self) -> None:
        expected = len(_SIZES[self.shape].split(","))
        if len(self.size) != expected or min(self.size) <= 0:
            self.fail(
                "size",
                f"of a {self.shape.value} must be {expected} positive numbers {_SIZES[self.shape]} [m], "
                f"got {list(self.size)}",
            )
        if self.velocity is not None and len(self.velocity) != 3:
            self.fail("velocity", f"must be 3 numbers (vx, vy, vz) [m/s], got {list(self.velocity)}")


@dataclass(frozen=True)
class ObstacleAvoidanceConfig(Section):
    """Obstacle avoidance (arms), a secondary task summed with the others before projection: every robot
    link and the camera kept farther than d_safe from every [[obstacles]] entry, never closer than d_critical."""

    TABLE = "obstacle_avoidance"
    d_safe: float = setting(0.08, "activation distance: the task acts below it", unit="m", valid=POSITIVE)
    d_critical: float = setting(0.03, "the distance never to cross; 0 < d_critical < d_safe", unit="m", valid=POSITIVE)
    lambda_tune: float = setting(0.7, "push-back speed factor", valid=Range(0.0, 1.0, high_included=True))
    recovery_gain: float = setting(1.0, "pull-back gain below d_critical", unit="1/s", valid=POSITIVE)
    pivot_floor: float = setting(
        1e-2, "a pair whose escape direction P passes less than this is not free", valid=Range(0.0, 1.0)
    )

    def check(self) -> None:
        if not self.d_critical < self.d_safe:
            self.fail("d_critical", f"must be < d_safe, got d_critical = {self.d_critical}, d_safe = {self.d_safe}")


@dataclass(frozen=True)
class OccluderConfig(Section):
    """An occluder (arms, rendered features): a dark disc placed in the world at time ``at``, static from then
    on or translating at ``velocity`` (a hand or a tool passing between the camera and the target). It
    collides with nothing."""

    TABLE = "occluder"
    pose: Vec6 = setting(
        None,
        "the disc's centre and orientation in the world frame (its face normal is its z axis)",
        unit="m, deg",
        required=True,
    )
    radius: float = setting(None, "disc radius", unit="m", valid=POSITIVE, required=True)
    at_s: float = setting(0.0, "time at which it enters the scene", key="at", unit="s", valid=NON_NEGATIVE)
    velocity: tuple[float, ...] | None = setting(
        None, "a moving disc: constant translation velocity in the world frame from `at` on (3 numbers)", unit="m/s"
    )

    def check(self) -> None:
        if self.velocity is not None and len(self.velocity) != 3:
            self.fail("velocity", f"must be 3 numbers (vx, vy, vz) [m/s], got {list(self.velocity)}")


@dataclass(frozen=True)
class OcclusionAvoidanceConfig(Section):
    """Occlusion avoidance (arms, rendered), a secondary task summed with the others before projection: the
    occluder's image kept farther than margin_safe from every feature, never closer than margin_critical."""

    TABLE = "occlusion_avoidance"
    margin_safe: float = setting(40.0, "activation margin: the task acts below it", unit="px", valid=POSITIVE)
    margin_critical: float = setting(
        15.0, "the margin never to cross; 0 < margin_critical < margin_safe", unit="px", valid=POSITIVE
    )
    lambda_tune: float = setting(0.7, "push-back speed factor", valid=Range(0.0, 1.0, high_included=True))
    recovery_gain: float = setting(1.0, "push-back gain below margin_critical", unit="1/s", valid=POSITIVE)
    pivot_floor: float = setting(
        1e-2, "a margin whose escape direction P passes less than this is not free", valid=Range(0.0, 1.0)
    )

    def check(self) -> None:
        if not self.margin_critical < self.margin_safe:
            self.fail(
                "margin_critical",
                f"must be < margin_safe, got margin_critical = {self.margin_critical}, "
                f"margin_safe = {self.margin_safe}",
            )
