"""Plug-ins named by import path in tests (``"vsredund_test_plugins:side_step"``): tests/ is on sys.path."""

from __future__ import annotations

import dataclasses

import numpy as np

from vsredund.config import Scenario
from vsredund.control import RedundancyController, TaskContext
from vsredund.scenario_parts import depth_mode
from vsredund.spatial import inverse, pose_from_vector, skew, thetau_from_rotation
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


class PoseTask:
    """A 6-dimensional main task that is not image points: position-based servoing in ViSP's ``cdMc``
    convention, s = (t, θu) of the current camera in the desired one (vpFeatureTranslation(cdMc),
    vpFeatureThetaU(cdRc)), s* = 0. From the true pose (the free camera's and the analytic arms' measurement).

    L = [[cdRc, 0], [0, L_ω]], L_ω = I + (θ/2)[u]× + (1 − sinc θ / sinc²(θ/2)) [u]×² (Chaumette & Hutchinson
    2006, eq 23; the sign of the θ/2 term is that of cdRc)."""

    names = ("tx", "ty", "tz", "tux", "tuy", "tuz")
    image_points = False

    def __init__(self, T_cd_target: np.ndarray) -> None:
        self.T_cd_target = T_cd_target
        self.s_star = np.zeros(6)

    def _cd_c(self, ctx) -> np.ndarray:
        return self.T_cd_target @ inverse(ctx.measurement.T_cam_target)

    def compute_features(self, ctx) -> np.ndarray:
        T = self._cd_c(ctx)
        return np.concatenate([T[:3, 3], thetau_from_rotation(T[:3, :3])])

    def compute_error(self, ctx) -> np.ndarray:
        return self.compute_features(ctx) - self.s_star

    def compute_jacobian(self, ctx) -> np.ndarray:
        T = self._cd_c(ctx)
        tu = thetau_from_rotation(T[:3, :3])
        theta = float(np.linalg.norm(tu))
        U = skew(tu / theta) if theta > 1e-12 else np.zeros((3, 3))
        sinc = np.sinc(theta / np.pi)  # numpy's sinc is sin(πx)/(πx)
        sinc_half = np.sinc(theta / (2 * np.pi))
        L_w = np.eye(3) + theta / 2 * U + (1 - sinc / sinc_half**2) * U @ U
        L = np.zeros((6, 6))
        L[:3, :3], L[3:, 3:] = T[:3, :3], L_w
        return L


def pose_task(scenario: Scenario) -> PoseTask:
    return PoseTask(pose_from_vector(np.array(scenario.camera.goal)))
