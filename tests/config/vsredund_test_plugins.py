"""Plug-ins named by import path in tests (``"vsredund_test_plugins:side_step"``): tests/ is on sys.path."""

from __future__ import annotations

import dataclasses

import numpy as np

from vsredund.build import depth_mode
from vsredund.config import Scenario
from vsredund.control import RedundancyController, TaskContext
from vsredund.spatial import pose_from_vector
from vsredund.vision import PointFeatureTask, project_points, square_corners


class SideStep:
    """g: a constant camera twist of 5 cm/s along y, as joint velocities."""

    def joint_velocity(self, ctx: TaskContext) -> np.ndarray:
        twist = np.array([0.0, 0.05, 0.0, 0.0, 0.0, 0.0])
        return twist if ctx.J_cam is None else np.linalg.pinv(ctx.J_cam) @ twist


def side_step(scenario: Scenario) -> SideStep:
    return SideStep()


class FirstPointTwice(PointFeatureTask):
    """The image points with the first one weighted twice."""

    def compute_error(self, m):
        return self.weights * super().compute_error(m)

    def compute_jacobian(self, m):
        return self.weights[:, None] * super().compute_jacobian(m)

    weights = np.array([2.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])


def first_point_twice(scenario: Scenario) -> FirstPointTwice:
    T_cam_target_goal = pose_from_vector(np.array(scenario.camera.goal))
    s_star, Z_star = project_points(T_cam_target_goal, square_corners(scenario.target.side_m))
    return FirstPointTwice(s_star, Z_star, depth_mode(scenario))


def faster_controller(scenario: Scenario, tasks) -> RedundancyController:
    """The built-in controller with 1.5 times the scenario's gain: a controller factory's contract."""
    return RedundancyController(dataclasses.replace(scenario.controller, gain=1.5 * scenario.controller.gain), tasks)
