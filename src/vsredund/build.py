"""From a validated :class:`Scenario` to a ready :class:`ServoLoop` (plant, controller, desired features).

The free camera needs nothing beyond numpy; arm plants import their simulator adapters lazily here, so
`vsredund run` on a free-camera scenario never pays for mujoco, pinocchio or OpenCV.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vsredund.control.controller import RedundancyController
from vsredund.control.joint_limits import GradientJointLimitAvoidance, IterativeJointLimitAvoidance
from vsredund.control.secondary import ConstantJointVelocity, ConstantTwist, SecondaryTask
from vsredund.errors import ScenarioError, UnreachableError
from vsredund.plant import Plant
from vsredund.scenario import Scenario
from vsredund.servo import ServoLoop
from vsredund.sim.free_camera import FreeCamera
from vsredund.spatial import inverse, pose_from_vector
from vsredund.vision.features import project_points, square_corners


def secondary_tasks(
    scenario: Scenario, q_min: np.ndarray | None = None, q_max: np.ndarray | None = None
) -> list[SecondaryTask]:
    """The scenario's secondary tasks; the controller sums their g before projecting (P·Σg).

    A ``[joint_limits]`` task needs the arm's joint limits ``q_min``/``q_max`` (rad), given by
    :func:`build_arm_loop`."""
    tasks: list[SecondaryTask] = []
    if scenario.secondary_twist is not None:
        tasks.append(ConstantTwist(np.array(scenario.secondary_twist)))
    if scenario.secondary_joint_velocity is not None:
        tasks.append(ConstantJointVelocity(np.array(scenario.secondary_joint_velocity)))
    if scenario.joint_limit_task is not None:
        if q_min is None or q_max is None:
            raise ScenarioError(f"{scenario.path or scenario.name}: [joint_limits] needs the arm's joint limits")
        p = scenario.joint_limit_params
        if scenario.joint_limit_task == "gradient":
            tasks.append(GradientJointLimitAvoidance(q_min, q_max, rho=p["rho"], gain_rad_s=p["gain"]))
        else:
            tasks.append(
                IterativeJointLimitAvoidance(
                    q_min,
                    q_max,
                    rho=p["rho"],
                    rho1=p["rho1"],
                    lambda_tune=p["lambda_tune"],
                    recovery_gain_per_s=p["recovery_gain"],
                    pivot_floor=p["pivot_floor"],
                    max_correction_rad_s=p.get("max_correction", math.inf),
                )
            )
    return tasks


def build_loop(scenario: Scenario) -> ServoLoop:
    if scenario.plant != "free-camera":
        return build_arm_loop(scenario)
    corners = square_corners(scenario.target_side_m)
    s_star, Z_star = project_points(pose_from_vector(np.array(scenario.goal)), corners)
    plant = FreeCamera(
        pose_from_vector(np.array(scenario.start)),
        corners,
        max_linear_speed=scenario.max_linear_speed,
        max_angular_speed_rad=scenario.max_angular_speed_rad,
    )
    return _servo_loop(scenario, plant, s_star, Z_star, secondary_tasks(scenario))


def _servo_loop(
    scenario: Scenario, plant: Plant, s_star: np.ndarray, Z_star: np.ndarray, tasks: list[SecondaryTask], **arm: Any
) -> ServoLoop:
    """The loop settings every plant shares; `arm` adds joint names, limits and run extras for arms."""
    return ServoLoop(
        plant=plant,
        controller=RedundancyController(scenario.controller, tasks),
        s_star=s_star,
        Z_star=Z_star,
        depth_mode=scenario.depth,
        dt_s=scenario.dt_s,
        max_iterations=scenario.max_iterations,
        tolerance=scenario.tolerance,
        **arm,
    )


def _joint_vector(scenario: Scenario, key: str, values: tuple[float, ...], n: int) -> np.ndarray:
    if len(values) != n:
        raise ScenarioError(
            f"{scenario.path or scenario.name}: {key} must have {n} values for {scenario.plant}, got {len(values)}"
        )
    return np.array(values)


def _taught_desired(
    scenario: Scenario,
    kin: Any,
    sim: Any,
    camera: Any,
    T_world_target: np.ndarray,
    T_cam_target_goal: np.ndarray,
    s_nominal: np.ndarray,
    q_start: np.ndarray,
    extras: dict[str, object],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``[vision] desired = "taught"``: IK to the goal camera pose, render there, detect: s* from the image.

    Z* (for the "desired"/"mean" matrices) comes from the pose reached at the goal configuration, or from
    the pose estimated on the taught corners when the depth is estimated. ``extras`` gets the taught
    corners' error against the analytic projection [px] (``taught_error_px``)."""
    from vsredund.vision.rendered import teach_desired

    where = str(scenario.path or scenario.name)
    q_goal = _solve_ik(
        kin,
        T_world_target @ inverse(T_cam_target_goal),
        q_start,
        f"{where}: [vision] desired = 'taught': [camera] goal = {list(scenario.goal)} cannot be reached by "
        f"{scenario.plant}",
    )
    try:
        s_star, corners_px, T_est = teach_desired(
            sim,
            camera,
            q_goal,
            s_nominal,
            side_m=scenario.target_side_m,
            T_cam_target_prior=T_cam_target_goal,
            supersample=_supersample(scenario),
        )
    except ValueError as exc:
        raise ScenarioError(f"{where}: [vision] desired = 'taught': {exc}") from None
    sim.set_q(q_start)
    T_cam_target_reached = inverse(kin.camera_pose_and_jacobian(q_goal)[0]) @ T_world_target
    corners = square_corners(scenario.target_side_m)
    _, Z_reached = project_points(T_cam_target_reached, corners)
    Z_star = (corners @ T_est[:3, :3].T + T_est[:3, 3])[:, 2] if scenario.depth_estimated else Z_reached
    truth_px = camera.project(corners @ T_cam_target_reached[:3, :3].T + T_cam_target_reached[:3, 3])
    extras["taught_error_px"] = float(np.linalg.norm(corners_px - truth_px, axis=1).max())
    return s_star, Z_star, T_est


def _solve_ik(kin: Any, T_world_cam: np.ndarray, seed: np.ndarray, what: str) -> np.ndarray:
    """IK for a camera pose the scenario asks for; an unreachable one names the scenario and the key."""
    try:
        return np.asarray(kin.solve_ik(T_world_cam, seed))
    except UnreachableError as exc:
        raise UnreachableError(f"{what}: {exc}") from None


def _supersample(scenario: Scenario) -> int:
    from vsredund.vision.rendered import SUPERSAMPLE

    return SUPERSAMPLE if scenario.vision_antialiasing == "supersample" else 1


def build_arm_loop(scenario: Scenario) -> ServoLoop:
    """Panda / UR5: Pinocchio kinematics, start by IK (or given joints), features from the chosen source."""
    from vsredund.robot.kinematics import ArmKinematics
    from vsredund.sim.arm_plant import AnalyticFeatures, ArmPlant
    from vsredund.vision.source import FeatureSource

    kin = ArmKinematics(scenario.plant)
    desc = kin.description
    where = str(scenario.path or scenario.name)
    T_world_target = (
        desc.T_world_target
        if scenario.target_pose_world is None
        else pose_from_vector(np.array(scenario.target_pose_world))
    )
    corners = square_corners(scenario.target_side_m)
    T_cam_target_goal = pose_from_vector(np.array(scenario.goal))
    s_star, Z_star = project_points(T_cam_target_goal, corners)

    if scenario.robot_start_joints is not None:
        q_start = _joint_vector(scenario, "[robot] start_joints", scenario.robot_start_joints, kin.n)
        if not kin.within_limits(q_start):
            raise ScenarioError(f"{where}: [robot] start_joints is outside the joint limits of {scenario.plant}")
    else:
        seed = (
            kin.q_home
            if scenario.robot_seed is None
            else _joint_vector(scenario, "[robot] seed", scenario.robot_seed, kin.n)
        )
        q_start = _solve_ik(
            kin,
            T_world_target @ inverse(pose_from_vector(np.array(scenario.start))),
            seed,
            f"{where}: [camera] start = {list(scenario.start)} cannot be reached by {scenario.plant} "
            f"with the target at {np.round(T_world_target[:3, 3], 4).tolist()} m",
        )
    if scenario.secondary_joint_velocity is not None:
        _joint_vector(scenario, "[secondary] joint_velocity", scenario.secondary_joint_velocity, kin.n)

    sim = None
    rendered = scenario.vision_features == "rendered"
    if scenario.robot_mode == "dynamic" or rendered:
        from vsredund.sim.mujoco import MujocoArm

        samples = None
        if rendered:
            # antialiasing of the wrist image: the measured trade-offs are in vision/rendered.py
            from vsredund.vision.rendered import MSAA_SAMPLES

            samples = MSAA_SAMPLES if scenario.vision_antialiasing == "msaa" else 0
        sim = MujocoArm(desc, offscreen_samples=samples)
        sim.set_target(T_world_target, scenario.target_side_m)
    source: FeatureSource = AnalyticFeatures(corners)
    # the activation band's ρ goes into the run's extras, for metrics.band_iterations
    extras: dict[str, object] = (
        {} if scenario.joint_limit_task is None else {"joint_limit_rho": scenario.joint_limit_params["rho"]}
    )
    if rendered and sim is not None:
        from vsredund.vision.camera import PinholeCamera
        from vsredund.vision.rendered import RenderedFeatures

        camera = PinholeCamera(scenario.width_px, scenario.height_px, scenario.fovy_deg)
        T_cam_target_desired = T_cam_target_goal  # the IPPE prior of the first estimated pose
        if scenario.vision_desired == "taught":
            s_star, Z_star, T_cam_target_desired = _taught_desired(
                scenario, kin, sim, camera, T_world_target, T_cam_target_goal, s_star, q_start, extras
            )
        occluder_at = scenario.vision_occluder_at_s
        source = RenderedFeatures(
            sim,
            camera,
            corners,
            s_star,
            sync_joints=scenario.robot_mode == "kinematic",
            noise_std_grey=scenario.vision_noise_std_grey,
            blur_sigma_px=scenario.vision_blur_px,
            side_m=scenario.target_side_m,
            estimate_depth=scenario.depth_estimated,
            T_cam_target_prior=T_cam_target_desired,
            occluder_iteration=None if occluder_at is None else round(occluder_at / scenario.dt_s),
            supersample=_supersample(scenario),
        )
    plant = ArmPlant(kin, q_start, T_world_target, source, mode=scenario.robot_mode, sim=sim)
    return _servo_loop(
        scenario,
        plant,
        s_star,
        Z_star,
        secondary_tasks(scenario, kin.q_min, kin.q_max),
        joint_names=kin.joint_names,
        q_min=kin.q_min,
        q_max=kin.q_max,
        qdot_max=kin.qdot_max,
        extras=extras,
    )
