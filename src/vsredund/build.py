"""From a validated :class:`Scenario` to a ready :class:`ServoLoop` (plant, controller, desired features): the
one assembly. Every caller (the API, every CLI command, check, sweep workers, the bench, the compiled engine's
lowering) builds its loop with :func:`build_loop`, and what a caller adds (observers, a row sink, its own
secondary tasks, feature task or controller: :class:`Parts`) is composed here, before the loop exists, never
written into a built loop afterwards.

The scenario's own parts come from :mod:`vsredund.scenario_parts` (secondary tasks, desired features), an arm's
plant from :mod:`vsredund.build_arm`, imported only for an arm: `vsredund run` on a free-camera scenario never
pays for mujoco, pinocchio or OpenCV.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from vsredund.config import FREE_CAMERA, Scenario
from vsredund.control.controller import RedundancyController
from vsredund.control.secondary import SecondaryTask
from vsredund.errors import ScenarioError
from vsredund.plant import Plant
from vsredund.plugins import load_plugin
from vsredund.scenario_parts import depth_mode, desired_features, secondary_tasks
from vsredund.servo import Controller, ServoLoop, ServoObserver
from vsredund.sim.free_camera import FreeCamera
from vsredund.spatial import pose_from_vector
from vsredund.trajectory import RowSink
from vsredund.vision.features import square_corners
from vsredund.vision.tasks import FeatureTask, PointFeatureTask

if TYPE_CHECKING:  # adapters imported lazily below: a free-camera build never loads them
    from vsredund.robot.kinematics import ArmKinematics

__all__ = ["NO_PARTS", "PLANTS", "ControllerFactory", "Parts", "build_loop"]

# a controller of your own, or what makes one from the scenario and its secondary tasks (as [controller] custom)
ControllerFactory = Callable[[Scenario, list[SecondaryTask]], Controller]


@dataclass(frozen=True)
class Parts:
    """What a caller adds to the scenario's own parts (the keyword arguments of :func:`vsredund.run`).

    ``secondary_tasks`` are summed with the scenario's (P·Σg). ``feature_task`` replaces the image points and
    ``controller`` the built-in controller; a controller *instance* cannot receive the secondary tasks, so it is
    refused when there are any (pass a factory ``(scenario, tasks) -> Controller`` instead), and either
    replacement is refused when the scenario names its own plug-in for it: nothing is dropped silently."""

    observers: Sequence[ServoObserver] = ()
    secondary_tasks: Sequence[SecondaryTask] = ()
    feature_task: FeatureTask | None = None
    controller: Controller | ControllerFactory | None = None
    row_sink: RowSink | None = None

    @property
    def any(self) -> bool:
        """Whether anything is added (the compiled engine runs only the scenario's own parts)."""
        return bool(
            self.observers or self.secondary_tasks or self.feature_task is not None or self.controller is not None
        )


NO_PARTS = Parts()


def build_loop(scenario: Scenario, parts: Parts = NO_PARTS) -> ServoLoop:
    """A ready loop for `scenario`: plant, point-feature task, controller and its secondary tasks, with the
    caller's `parts` composed in (:class:`Parts`); the plant's builder from :data:`PLANTS`."""
    return PLANTS["arm" if scenario.plant.is_arm else FREE_CAMERA](scenario, parts)


def _free_camera_loop(scenario: Scenario, parts: Parts) -> ServoLoop:
    """The ideal free-flying camera: the state is T_cam_target, the features the projection of the truth."""
    corners = square_corners(scenario.target.side_m)
    s_star, Z_star = desired_features(scenario, pose_from_vector(np.array(scenario.camera.goal)), corners)
    plant = FreeCamera(
        pose_from_vector(np.array(scenario.camera.start)),
        corners,
        max_linear_speed=scenario.max_linear_speed,
        max_angular_speed_rad=scenario.max_angular_speed_rad,
    )
    return _servo_loop(scenario, parts, plant, s_star, Z_star, secondary_tasks(scenario))


def _servo_loop(
    scenario: Scenario,
    parts: Parts,
    plant: Plant,
    s_star: np.ndarray,
    Z_star: np.ndarray,
    tasks: list[SecondaryTask],
    taught_error_px: float | None = None,
    kinematics: ArmKinematics | None = None,
) -> ServoLoop:
    """The loop settings every plant shares."""
    tasks = [*tasks, *parts.secondary_tasks]
    return ServoLoop(
        controller=_controller(scenario, parts, tasks),
        task=_feature_task(scenario, parts, s_star, Z_star, taught_error_px),
        observers=list(parts.observers),
        row_sink=parts.row_sink,
        plant=plant,
        dt_s=scenario.dt_s,
        max_iterations=scenario.max_iterations,
        tolerance=scenario.tolerance,
        max_command_linear_speed_mps=scenario.max_command_linear_speed,
        max_command_angular_speed_rad_s=scenario.max_command_angular_speed_rad,
        max_command_joint_speed_rad_s=scenario.max_command_joint_speed,
        goal_depths_m=Z_star,
        kinematics=kinematics,
    )


def _controller(scenario: Scenario, parts: Parts, tasks: list[SecondaryTask]) -> Controller:
    """The built-in controller, the scenario's plug-in or the caller's, each given every secondary task."""
    custom, given = scenario.controller.custom, parts.controller
    if given is None:
        if custom is None:
            return RedundancyController(scenario.controller, tasks, check_inputs=False)
        return load_plugin(scenario, "[controller] custom", custom)(scenario, tasks)
    if custom is not None:
        raise ScenarioError(
            f"{scenario.label}: names its own controller ([controller] custom = {custom!r}): pass controller= "
            "or keep that key, not both"
        )
    if hasattr(given, "compute"):  # an instance: it owns its tasks, so there must be none to hand it
        if tasks:
            names = ", ".join(type(t).__name__ for t in tasks)
            raise ScenarioError(
                f"{scenario.label}: controller={type(given).__name__}(...) replaces the controller that would have "
                f"received the secondary tasks ({names}); pass a factory controller=lambda scenario, tasks: ... "
                "that gives them to yours, or remove them (the scenario's [secondary] table, secondary_tasks=)"
            )
        return cast(Controller, given)
    return cast(ControllerFactory, given)(scenario, tasks)


def _feature_task(
    scenario: Scenario, parts: Parts, s_star: np.ndarray, Z_star: np.ndarray, taught_error_px: float | None
) -> FeatureTask:
    """The image points (which report their taught s*'s error), the scenario's plug-in or the caller's task."""
    named = scenario.controller.feature_task
    if parts.feature_task is not None:
        if named is not None:
            raise ScenarioError(
                f"{scenario.label}: names its own feature task ([controller] feature_task = {named!r}): pass "
                "feature_task= or keep that key, not both"
            )
        return parts.feature_task
    if named is not None:
        return load_plugin(scenario, "[controller] feature_task", named)(scenario)
    return PointFeatureTask(s_star, Z_star, depth_mode(scenario), taught_error_px=taught_error_px)


def _arm_loop(scenario: Scenario, parts: Parts) -> ServoLoop:
    """Any arm, from its robot folder (:func:`vsredund.build_arm.build_arm`)."""
    from vsredund.build_arm import build_arm

    arm = build_arm(scenario)
    return _servo_loop(
        scenario, parts, arm.plant, arm.s_star, arm.Z_star, arm.tasks, arm.taught_error_px, arm.kinematics
    )


# The registry of plants: a loop builder per kind of plant (every arm is one kind, its robot being data). The
# other registries: vsredund.scenario_parts.SECONDARY_TASKS, vsredund.build_arm.FEATURE_SOURCES.
PLANTS: dict[str, Callable[[Scenario, Parts], ServoLoop]] = {FREE_CAMERA: _free_camera_loop, "arm": _arm_loop}
