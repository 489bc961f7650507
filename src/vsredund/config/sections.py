"""A scenario as a tree of frozen, validated sections: one per TOML table, each owning its defaults and checks.

    Scenario (top-level keys)
      ├── target       [target]        the square board
      ├── camera       [camera]        start / goal poses, intrinsics of the wrist camera
      ├── controller   [controller]    law, projector, gain schedule, switching band, interaction matrix
      ├── secondary    [secondary]     constant twist / joint velocity g
      ├── robot        [robot]         arms: start configuration, kinematic or dynamic
      ├── vision       [vision]        arms: rendered or analytic features, image corruption
      ├── joint_limits [joint_limits]  arms: joint-limit avoidance (optional)
      ├── obstacles    [[obstacles]]   arms: obstacle geoms, static or moving (an array of tables)
      ├── obstacle_avoidance [obstacle_avoidance]  arms: the task keeping the robot away from them (optional)
      ├── occluder     [occluder]      arms, rendered: a dark disc entering the view at a time (optional)
      └── occlusion_avoidance [occlusion_avoidance]  arms, rendered: keep its image off the features (optional)

Values keep the units of the files (poses (t [m], θu [deg]), twists (m/s, deg/s)); the few conversions the
loop needs are properties, computed the one way the code always has (runs stay bit-identical).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vsredund.config.arm import JointLimitsConfig, RobotConfig, VisionConfig
from vsredund.config.avoidance import (
    ObstacleAvoidanceConfig,
    ObstacleConfig,
    OccluderConfig,
    OcclusionAvoidanceConfig,
)
from vsredund.config.enums import (
    DepthChoice,
    DesiredSource,
    FeatureSource,
    GainSchedule,
    Law,
    Projector,
    Switch,
)
from vsredund.config.fields import NON_NEGATIVE, POSITIVE, ConfigError, Range, Section, Vec6, internal, setting
from vsredund.config.plant import ARM_ONLY, PlantRef

# Load-time bounds: beyond them the first iteration cannot be computed meaningfully (overflow, a projection
# through the optical centre, a render the GL context cannot allocate), so the file is refused (exit 2).
MAX_SIDE_M = 10.0
MAX_DISTANCE_M = 100.0
MAX_THETAU_DEG = 360.0
MIN_DEPTH_M = 1e-3
MAX_FOVY_DEG = 180.0
MAX_IMAGE_PX = 4096
# the trajectory is preallocated (about 0.5 kB a row): 10^6 rows, 11 h at dt = 0.04 s, stay within memory
MAX_ITERATIONS = 1_000_000
# Default convergence thresholds on ||e|| (normalised coordinates). Analytic features are exact, so 1e-4 is
# the paper's; rendered corners carry ~0.1 px RMS detection error, 0.1 / 208 px of focal length = 5e-4 per
# coordinate, sqrt(8) x 5e-4 = 1.4e-3 for the eight: 2e-3 is the smallest value they reach reliably (the docs).
ANALYTIC_TOLERANCE = 1e-4
RENDERED_TOLERANCE = 2e-3


def _sci(value: float) -> str:
    """1e-4 rather than 1e-04 or 0.0001, as the docs write tolerances."""
    return f"{value:.0e}".replace("e-0", "e-")


_POSE_BOUNDS = f" (tz >= {MIN_DEPTH_M * 1e3:g} mm, |t| <= {MAX_DISTANCE_M:g} m, |theta-u| <= {MAX_THETAU_DEG:g} deg)"

__all__ = [
    "ANALYTIC_TOLERANCE",
    "RENDERED_TOLERANCE",
    "CameraConfig",
    "ControllerConfig",
    "JointLimitsConfig",
    "ObstacleAvoidanceConfig",
    "ObstacleConfig",
    "OccluderConfig",
    "OcclusionAvoidanceConfig",
    "RobotConfig",
    "Scenario",
    "SecondaryConfig",
    "TargetConfig",
    "VisionConfig",
]


_IMPORT_PATH = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


def check_import_paths(section: Section, key: str, paths: tuple[str, ...]) -> None:
    """Plug-ins are named 'package.module:attribute' (imported when the loop is built, see vsredund.plugins)."""
    for path in paths:
        if not _IMPORT_PATH.match(path):
            section.fail(key, f"= {path!r} is not an import path 'package.module:attribute'")


@dataclass(frozen=True)
class TargetConfig(Section):
    TABLE = "target"
    side_m: float = setting(
        0.2, "side of the square target", key="side", unit="m", valid=Range(0.0, MAX_SIDE_M, high_included=True)
    )
    pose: Vec6 | None = setting(
        None,
        "arms: target pose in the world frame (default: the robot model's, [0.45, 0, 0.001, 180, 0, 0] for both)",
        unit="m, deg",
    )

    def check(self) -> None:
        if self.pose is not None:
            _check_pose(self, "pose", self.pose)


@dataclass(frozen=True)
class CameraConfig(Section):
    TABLE = "camera"
    start: Vec6 = setting(None, "initial target pose in the camera frame" + _POSE_BOUNDS, unit="m, deg", required=True)
    goal: Vec6 = setting(None, "desired target pose in the camera frame" + _POSE_BOUNDS, unit="m, deg", required=True)
    fovy_deg: float = setting(
        60.0, "rendered: vertical field of view", key="fovy", unit="deg", valid=Range(0.0, MAX_FOVY_DEG)
    )
    width_px: int = setting(
        320, "rendered: image width", key="width", unit="px", valid=Range(1, MAX_IMAGE_PX, True, True)
    )
    height_px: int = setting(
        240, "rendered: image height", key="height", unit="px", valid=Range(1, MAX_IMAGE_PX, True, True)
    )

    def check(self) -> None:
        for key in ("start", "goal"):
            pose = getattr(self, key)
            _check_pose(self, key, pose)
            tz = pose[2]
            if tz < MIN_DEPTH_M:  # the projection x = X/Z needs Z well away from 0
                self.fail(
                    key,
                    f"must have the target in front of the camera, at tz >= {MIN_DEPTH_M} m, got tz = {tz} m",
                )


@dataclass(frozen=True)
class ControllerConfig(Section):
    TABLE = "controller"
    law: Law = setting(Law.CLASSIC, "main-task law: eq 2, eq 10, eq 27")
    projector: Projector = setting(Projector.SWITCHED, "P_e (eq 2), P_||e|| (eq 9), P_lambda (eq 24)")
    gain: float = setting(0.5, "lambda, or lambda_0 for the schedules", unit="1/s", valid=POSITIVE)
    gain_schedule: GainSchedule = setting(
        GainSchedule.CONSTANT, "lambda, lambda_0 ||e|| (Fig. 2d), lambda_0 beta (eq 30)"
    )
    e0: float = setting(0.1, "switching ends: lambda-bar = 0 below (eq 25)", valid=NON_NEGATIVE)
    e1: float = setting(0.3, "switching starts: lambda-bar = 1 above (eq 25); e0 < e1")
    switch: Switch = setting(
        Switch.PAPER,
        "lambda-bar of eq 25 (the rescaled sigmoid), or ViSP 3.5's raw sigmoid of eq 26 (jumps of 0.25 % at e0 "
        "and e1; with e0 = 0.1, e1 = 0.7 it reproduces vpServo::secondaryTask(g, true))",
    )
    depth: DepthChoice = setting(
        DepthChoice.CURRENT,
        "interaction matrix: L(s,Z), L(s*,Z*), their mean, or L(s,Z^) with Z^ from the square's pose "
        "estimated on the detected corners (estimated: rendered features only)",
    )

    feature_task: str | None = setting(
        None, "your own main feature task instead of the image points: 'package.module:factory', factory(scenario)"
    )
    custom: str | None = setting(
        None,
        "your own controller (law/projector) instead of eq 24-31: 'package.module:factory', "
        "factory(scenario, secondary_tasks)",
    )

    def check(self) -> None:
        check_import_paths(self, "feature_task", () if self.feature_task is None else (self.feature_task,))
        check_import_paths(self, "custom", () if self.custom is None else (self.custom,))
        if not self.e0 < self.e1:  # eq 25 is undefined otherwise
            self.fail("e0", f"must be < e1, got e0 = {self.e0}, e1 = {self.e1}")


@dataclass(frozen=True)
class SecondaryConfig(Section):
    TABLE = "secondary"
    velocity: Vec6 | None = setting(None, "g as a constant camera twist, camera frame", unit="m/s, deg/s")
    joint_velocity: tuple[float, ...] | None = setting(None, "arms: g as a constant joint velocity", unit="rad/s")
    tasks: tuple[str, ...] = setting(
        (), "your own secondary tasks: import paths 'package.module:factory', each called as factory(scenario)"
    )

    def check(self) -> None:
        check_import_paths(self, "tasks", self.tasks)

    @property
    def twist_cam(self) -> tuple[float, ...] | None:
        """g as (m/s, rad/s); the file's deg/s converted by numpy's deg2rad (the historical rounding)."""
        v = self.velocity
        return None if v is None else (*v[:3], *np.deg2rad(v[3:]).tolist())


def _check_pose(section: Section, key: str, pose: Vec6) -> None:
    """Bounds that keep the first iteration computable: a pose farther than MAX_DISTANCE_M or a rotation
    vector longer than MAX_THETAU_DEG is a typo, not an experiment (and its squares overflow)."""
    distance = math.hypot(*pose[:3])
    if distance > MAX_DISTANCE_M:
        section.fail(key, f"translation must be within {MAX_DISTANCE_M:g} m, got |t| = {distance:.3g} m")
    angle = math.hypot(*pose[3:])
    if angle > MAX_THETAU_DEG:
        section.fail(key, f"rotation theta-u must be within {MAX_THETAU_DEG:g} deg, got |theta-u| = {angle:.3g} deg")


# Sane ranges, refused at load time: below 0.1 ms a period integrates nothing a camera could see (dt = 1e-9
# "runs" 1500 iterations without moving), above 1 s the loop is no longer a servo.
DT_RANGE_S = Range(1e-4, 1.0, low_included=True, high_included=True)
_JOINT_SPEED_DEFAULT = 30.0  # rad/s: compared with, to refuse the key on the free camera
# what a free-camera scenario's arm-only tables must equal (built once: check() runs on every copy)
_ROBOT_DEFAULT, _VISION_DEFAULT = RobotConfig(), VisionConfig()


@dataclass(frozen=True, kw_only=True)  # keywords only: `name` (defaulted) stays first, before the required keys
class Scenario(Section):
    """A whole scenario. Build it from a file (:func:`vsredund.config.load_scenario`), in code, or vary one
    with :meth:`with_`; every way is validated the same."""

    TABLE = ""
    # One rule for the name: the `name` key if given, else the file's stem. It is what every output calls the
    # run: the summary line, figure columns, metrics.json, golden files, sweep rows and recordings.
    name: str = setting(
        None,
        "what outputs, golden files and messages call the scenario",
        default_text="the file's stem",
    )
    plant: PlantRef = setting(
        None, "what is servoed: the free camera, a bundled robot, or a robot folder (robot.toml)", required=True
    )
    camera: CameraConfig = setting(None, "start and goal", required=True)
    description: str = setting("", "one line shown by `vsredund list`")
    dt_s: float = setting(0.04, "control period", key="dt", unit="s", valid=DT_RANGE_S)
    max_iterations: int = setting(1500, "iteration budget", valid=Range(0, MAX_ITERATIONS, high_included=True))
    tolerance_given: float | None = setting(
        None,
        "converged once ||e|| < tolerance",
        key="tolerance",
        valid=POSITIVE,
        default_text=f"{_sci(ANALYTIC_TOLERANCE)} analytic, {_sci(RENDERED_TOLERANCE)} rendered features",
    )
    max_linear_speed: float | None = setting(
        None, "optional bound on the camera's ||v||: scales the whole command (q̇ on arms)", unit="m/s", valid=POSITIVE
    )
    max_angular_speed: float | None = setting(
        None, "optional bound on the camera's ||w||: scales the whole command (q̇ on arms)", unit="deg/s", valid=POSITIVE
    )
    # Runaway guard: a command beyond these stops the run with the likely cause. The bundled scenarios command
    # at most 0.56 m/s, 50.5 deg/s and 2.45 rad/s on a joint: the defaults leave a margin of 12x or more.
    max_command_linear_speed: float = setting(
        10.0, "runaway guard: a commanded ||v|| above this stops the run", unit="m/s", valid=POSITIVE
    )
    max_command_angular_speed: float = setting(
        720.0, "runaway guard: a commanded ||w|| above this stops the run", unit="deg/s", valid=POSITIVE
    )
    max_command_joint_speed: float = setting(
        _JOINT_SPEED_DEFAULT,
        "arms, runaway guard: a commanded |qdot_i| above this stops the run",
        unit="rad/s",
        valid=POSITIVE,
    )
    target: TargetConfig = field(default_factory=TargetConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    secondary: SecondaryConfig = field(default_factory=SecondaryConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    vision: VisionConfig = field(default_factory=VisionConfig)
    joint_limits: JointLimitsConfig | None = None
    obstacles: tuple[ObstacleConfig, ...] = ()
    obstacle_avoidance: ObstacleAvoidanceConfig | None = None
    occluder: OccluderConfig | None = None
    occlusion_avoidance: OcclusionAvoidanceConfig | None = None
    path: Any = internal()  # the file it was read from (a Path), None when built in code

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], **internal_fields: Any) -> Any:
        """As :meth:`Section.from_mapping`; without a `name` key the scenario is named by its file's stem
        (``internal_fields["path"]``), and one not read from a file must give a name."""
        if "name" not in values:
            path = internal_fields.get("path")
            if path is None:
                raise ConfigError("name is required for a scenario not read from a file (a file's is its stem)")
            values = {"name": Path(path).stem, **values}
        return super().from_mapping(values, **internal_fields)

    def check(self) -> None:
        if not self.name:
            raise ConfigError("name must not be empty (leave the key out to name the scenario by its file)")
        if not self.plant.is_arm:
            for table, section, default in (
                ("robot", self.robot, _ROBOT_DEFAULT),
                ("vision", self.vision, _VISION_DEFAULT),
            ):
                if section != default:
                    raise ConfigError(f"[{table}] {ARM_ONLY}")
            if self.max_command_joint_speed != _JOINT_SPEED_DEFAULT:
                raise ConfigError(f"max_command_joint_speed {ARM_ONLY}")
            for where, value in (
                ("[secondary] joint_velocity", self.secondary.joint_velocity),
                ("[target] pose", self.target.pose),
                ("[joint_limits]", self.joint_limits),
                ("[[obstacles]]", self.obstacles or None),
                ("[obstacle_avoidance]", self.obstacle_avoidance),
                ("[occluder]", self.occluder),
                ("[occlusion_avoidance]", self.occlusion_avoidance),
            ):
                if value is not None:
                    raise ConfigError(f"{where} {ARM_ONLY}")
        if self.obstacle_avoidance is not None and not self.obstacles:
            raise ConfigError("[obstacle_avoidance] needs at least one [[obstacles]] entry to avoid")
        if self.occluder is not None and self.vision.occluder_at_s is not None:
            raise ConfigError(
                "give either [occluder] (a disc where you put it) or [vision] occluder_at (on the line of sight to "
                "corner 0), not both: the scene has one occluder"
            )
        if self.occlusion_avoidance is not None and self.occluder is None and self.vision.occluder_at_s is None:
            raise ConfigError("[occlusion_avoidance] needs an occluder to avoid: [occluder] or [vision] occluder_at")
        if self.features is not FeatureSource.RENDERED:
            camera, vision = self.camera, self.vision
            needs_image = (
                ("[controller] depth = 'estimated'", self.controller.depth is DepthChoice.ESTIMATED),
                ("[vision] desired = 'taught'", self.vision.desired is DesiredSource.TAUGHT),
                ("[vision] occluder_at", self.vision.occluder_at_s is not None),
                ("[occluder]", self.occluder is not None),
                ("[occlusion_avoidance]", self.occlusion_avoidance is not None),
                ("[vision] noise_grey_std", not vision.is_default("noise_grey_std")),
                ("[vision] blur_px", not vision.is_default("blur_px")),
                ("[vision] antialiasing", not vision.is_default("antialiasing")),
                ("[camera] fovy", not camera.is_default("fovy_deg")),
                ("[camera] width", not camera.is_default("width_px")),
                ("[camera] height", not camera.is_default("height_px")),
            )
            for what, used in needs_image:
                if used:
                    raise ConfigError(
                        f"{what} needs rendered features: an arm plant with [vision] features = 'rendered' "
                        f"(the image, its corruptions and the camera intrinsics do not exist for {self._source_text})"
                    )

    @property
    def _source_text(self) -> str:
        return "the free camera" if not self.plant.is_arm else f"{self.plant.value} with analytic features"

    # --- what the loop needs, derived -------------------------------------------------------------
    @property
    def features(self) -> FeatureSource:
        """Where the features come from: the free camera has no image, its features are the projection."""
        return self.vision.features if self.plant.is_arm else FeatureSource.ANALYTIC

    @property
    def tolerance(self) -> float:
        """The file's tolerance, else the default of the feature source: rendered corners cannot reach 1e-4."""
        if self.tolerance_given is not None:
            return self.tolerance_given
        return RENDERED_TOLERANCE if self.features is FeatureSource.RENDERED else ANALYTIC_TOLERANCE

    @property
    def max_angular_speed_rad(self) -> float | None:
        return None if self.max_angular_speed is None else math.radians(self.max_angular_speed)

    @property
    def max_command_angular_speed_rad(self) -> float:
        return math.radians(self.max_command_angular_speed)

    @property
    def label(self) -> str:
        """How messages name this scenario: its file, or its name when built in code."""
        return str(self.path) if self.path is not None else f"scenario {self.name!r}"

    def with_(self, overrides: Mapping[str, Any] | None = None, **tables: Any) -> Scenario:
        """A validated copy with some keys changed, by TOML names: ``with_(controller={"gain": 0.8}, dt=0.02)``
        or dotted keys ``with_({"controller.gain": 0.8})``; ``joint_limits=None`` removes a table."""
        # Only the tables named are rebuilt (a sweep plans thousands of variants); a table's keys are merged
        # into the table in the order given, then the whole is checked as a file would be.
        changes: dict[str, Any] = {}
        for dotted, value in {**(overrides or {}), **tables}.items():
            head, _, key = dotted.partition(".")
            if not key and not isinstance(value, Mapping):
                changes[head] = value  # a top-level key, a whole array of tables, or None to remove a table
                continue
            keys = {key: value} if key else dict(value)
            current = changes[head] if head in changes else getattr(self, head, None)  # tables: key = field name
            if isinstance(current, Section):
                changes[head] = current.with_keys(keys)
            elif isinstance(current, Mapping):
                changes[head] = {**current, **keys}
            else:  # an absent optional table (or not a table: refused when the copy is checked)
                changes[head] = keys
        return self.with_keys(changes)
