"""Scenario configuration: frozen, validated sections with enums, and the TOML loader.

The bottom layer of vsredund (it imports nothing else of the package but :mod:`vsredund.errors` and the
package data's :mod:`vsredund.resources`)."""

from vsredund.config.enums import (
    Antialiasing,
    DepthChoice,
    DesiredSource,
    FeatureSource,
    GainSchedule,
    JointLimitTask,
    Law,
    ObstacleShape,
    Projector,
    RobotMode,
    Switch,
)
from vsredund.config.fields import ConfigError, describe
from vsredund.config.loader import (
    TABLES,
    load_scenario,
    parse_scenario,
    resolve_scenario,
    scenario_paths,
    scenarios_dir,
)
from vsredund.config.plant import FREE_CAMERA, PlantRef
from vsredund.config.sections import (
    CameraConfig,
    ControllerConfig,
    JointLimitsConfig,
    ObstacleAvoidanceConfig,
    ObstacleConfig,
    OccluderConfig,
    OcclusionAvoidanceConfig,
    RobotConfig,
    Scenario,
    SecondaryConfig,
    TargetConfig,
    VisionConfig,
)

__all__ = [
    "FREE_CAMERA",
    "TABLES",
    "Antialiasing",
    "CameraConfig",
    "ConfigError",
    "ControllerConfig",
    "DepthChoice",
    "DesiredSource",
    "FeatureSource",
    "GainSchedule",
    "JointLimitTask",
    "JointLimitsConfig",
    "Law",
    "ObstacleAvoidanceConfig",
    "ObstacleConfig",
    "ObstacleShape",
    "OccluderConfig",
    "OcclusionAvoidanceConfig",
    "PlantRef",
    "Projector",
    "RobotConfig",
    "RobotMode",
    "Scenario",
    "SecondaryConfig",
    "Switch",
    "TargetConfig",
    "VisionConfig",
    "describe",
    "load_scenario",
    "parse_scenario",
    "resolve_scenario",
    "scenario_paths",
    "scenarios_dir",
]
