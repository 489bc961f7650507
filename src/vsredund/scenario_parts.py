"""A scenario's own parts, made from its tables: its secondary tasks (the registry :data:`SECONDARY_TASKS`), its
desired features and the point task's depth choice. :mod:`vsredund.build` composes them with a caller's.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from vsredund.config import DepthChoice, JointLimitTask, Scenario
from vsredund.control.joint_limits import GradientJointLimitAvoidance, IterativeJointLimitAvoidance
from vsredund.control.obstacles import ObstacleAvoidance
from vsredund.control.occlusion import OcclusionAvoidance
from vsredund.control.secondary import ConstantJointVelocity, ConstantTwist, SecondaryTask
from vsredund.errors import ScenarioError
from vsredund.plugins import load_plugin
from vsredund.vision.features import DepthMode, project_points

__all__ = ["SECONDARY_TASKS", "JointRange", "depth_mode", "desired_features", "secondary_tasks"]


JointRange = tuple[np.ndarray, np.ndarray]  # an arm's joint limits (q_min, q_max) [rad]


def _constant_twist(scenario: Scenario, limits: JointRange | None) -> list[SecondaryTask]:
    twist = scenario.secondary.twist_cam
    return [] if twist is None else [ConstantTwist(np.array(twist))]


def _constant_joint_velocity(scenario: Scenario, limits: JointRange | None) -> list[SecondaryTask]:
    qdot = scenario.secondary.joint_velocity
    return [] if qdot is None else [ConstantJointVelocity(np.array(qdot))]


def _plugins(scenario: Scenario, limits: JointRange | None) -> list[SecondaryTask]:
    return [load_plugin(scenario, "[secondary] tasks", path)(scenario) for path in scenario.secondary.tasks]


def _joint_limits(scenario: Scenario, limits: JointRange | None) -> list[SecondaryTask]:
    jl = scenario.joint_limits
    if jl is None:
        return []
    if limits is None:
        raise ScenarioError(f"{scenario.label}: [joint_limits] needs the arm's joint limits")
    q_min, q_max = limits
    if jl.task is JointLimitTask.GRADIENT:
        return [GradientJointLimitAvoidance(q_min, q_max, rho=jl.rho, gain_rad_s=jl.gain)]
    return [
        IterativeJointLimitAvoidance(
            q_min,
            q_max,
            rho=jl.rho,
            rho1=jl.rho1,
            lambda_tune=jl.lambda_tune,
            recovery_gain_per_s=jl.recovery_gain,
            pivot_floor=jl.pivot_floor,
            max_correction_rad_s=math.inf if jl.max_correction is None else jl.max_correction,
        )
    ]


def _obstacle_avoidance(scenario: Scenario, limits: JointRange | None) -> list[SecondaryTask]:
    oa = scenario.obstacle_avoidance
    if oa is None:
        return []
    return [
        ObstacleAvoidance(
            oa.d_safe,
            oa.d_critical,
            lambda_tune=oa.lambda_tune,
            recovery_gain_per_s=oa.recovery_gain,
            pivot_floor=oa.pivot_floor,
        )
    ]


def _occlusion_avoidance(scenario: Scenario, limits: JointRange | None) -> list[SecondaryTask]:
    oc = scenario.occlusion_avoidance
    if oc is None:
        return []
    return [
        OcclusionAvoidance(
            oc.margin_safe,
            oc.margin_critical,
            lambda_tune=oc.lambda_tune,
            recovery_gain_per_s=oc.recovery_gain,
            pivot_floor=oc.pivot_floor,
        )
    ]


# The registry of secondary tasks: each builder reads its own table of the scenario and gives its tasks (none
# when the table is absent), in this order, which is the order of the sum Σg. A new kind of secondary task
# (or guard acting as one) is its class in control/ plus one builder here.
SECONDARY_TASKS: tuple[Callable[[Scenario, JointRange | None], list[SecondaryTask]], ...] = (
    _constant_twist,
    _constant_joint_velocity,
    _plugins,
    _joint_limits,
    _obstacle_avoidance,
    _occlusion_avoidance,
)


def secondary_tasks(scenario: Scenario, limits: JointRange | None = None) -> list[SecondaryTask]:
    """The scenario's secondary tasks, from every builder of :data:`SECONDARY_TASKS`; the controller sums their
    g before projecting (P·Σg). A ``[joint_limits]`` task needs the arm's joint limits (q_min, q_max) [rad],
    given by the arm's build (:mod:`vsredund.build_arm`)."""
    return [task for build in SECONDARY_TASKS for task in build(scenario, limits)]


def desired_features(
    scenario: Scenario, T_cam_target_goal: np.ndarray, corners: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """s* and Z* from [camera] goal; a goal whose corners are not all in front of the camera is bad input."""
    try:
        return project_points(T_cam_target_goal, corners)
    except ValueError as exc:
        raise ScenarioError(f"{scenario.label}: [camera] goal = {list(scenario.camera.goal)}: {exc}") from None


def depth_mode(scenario: Scenario) -> DepthMode:
    """The interaction matrix of the point task: "estimated" is L(s, Z) with Z from the estimated pose."""
    depth = scenario.controller.depth
    return DepthMode.CURRENT if depth is DepthChoice.ESTIMATED else DepthMode(depth.value)
