"""An arm's part of the assembly: Pinocchio kinematics from its robot folder, the start by IK (or given joints),
its MuJoCo scene (pooled), the feature source (the registry :data:`FEATURE_SOURCES`), the scene events and
the plant. Adapters are imported inside the functions: a free-camera build never loads them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from vsredund.config import DepthChoice, DesiredSource, FeatureSource, Scenario
from vsredund.config.enums import Antialiasing
from vsredund.control.secondary import SecondaryTask
from vsredund.errors import ScenarioError, UnreachableError
from vsredund.scenario_parts import desired_features, secondary_tasks
from vsredund.spatial import inverse, pose_from_vector
from vsredund.vision.features import project_points, square_corners

if TYPE_CHECKING:
    from vsredund.robot.kinematics import ArmKinematics
    from vsredund.sim.arm_plant import ArmPlant
    from vsredund.sim.mujoco import MujocoArm
    from vsredund.sim.mujoco.scene import ObstacleGeom
    from vsredund.vision.camera import PinholeCamera
    from vsredund.vision.source import FeatureSource as FeatureSourceContract

__all__ = ["FEATURE_SOURCES", "ArmBuild", "arm_start", "build_arm"]


class ArmBuild(NamedTuple):
    """What the arm gives the loop: its plant, the desired features s* and depths Z* [m], its secondary
    tasks, the taught s*'s error [px] (None unless taught) and its kinematics (the Context's)."""

    plant: ArmPlant
    s_star: np.ndarray
    Z_star: np.ndarray
    tasks: list[SecondaryTask]
    taught_error_px: float | None
    kinematics: ArmKinematics


class SourceInputs(NamedTuple):
    """What a feature source's builder reads (one value, so that every builder has the same signature)."""

    scenario: Scenario
    kin: ArmKinematics
    sim: MujocoArm
    corners: np.ndarray  # N×3 [m], target frame
    T_world_target: np.ndarray
    T_cam_target_goal: np.ndarray
    s_star: np.ndarray  # the nominal desired features, from the goal pose
    Z_star: np.ndarray
    q_start: np.ndarray  # [rad]


class SourceBuild(NamedTuple):
    source: FeatureSourceContract
    s_star: np.ndarray
    Z_star: np.ndarray
    camera: PinholeCamera | None  # the intrinsics, for a source that has an image
    taught_error_px: float | None


def _joint_vector(scenario: Scenario, key: str, values: tuple[float, ...], n: int) -> np.ndarray:
    if len(values) != n:
        raise ScenarioError(f"{scenario.label}: {key} must have {n} values for {scenario.plant}, got {len(values)}")
    return np.array(values)


def _taught_desired(
    scenario: Scenario,
    kin: ArmKinematics,
    sim: MujocoArm,
    camera: PinholeCamera,
    T_world_target: np.ndarray,
    T_cam_target_goal: np.ndarray,
    s_nominal: np.ndarray,
    q_start: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``[vision] desired = "taught"``: IK to the goal camera pose, render there, detect: s* from the image.

    Z* (for the "desired"/"mean" matrices) comes from the pose reached at the goal configuration, or from
    the pose estimated on the taught corners when the depth is estimated. Returns (s*, Z*, the estimated pose,
    the taught corners' error against the analytic projection [px]: ``taught_error_px``, which the point task
    reports)."""
    from vsredund.vision.rendered import teach_desired

    where = scenario.label
    q_goal = _solve_ik(
        kin,
        T_world_target @ inverse(T_cam_target_goal),
        q_start,
        f"{where}: [vision] desired = 'taught': [camera] goal = {list(scenario.camera.goal)} cannot be reached by "
        f"{scenario.plant}",
    )
    side_m = scenario.target.side_m
    try:
        sim.set_q(q_goal)  # the image is taught at the goal configuration
        s_star, corners_px, T_est = teach_desired(
            sim,
            camera,
            s_nominal,
            side_m=side_m,
            T_cam_target_prior=T_cam_target_goal,
            supersample=_supersample(scenario),
        )
    except ValueError as exc:
        raise ScenarioError(f"{where}: [vision] desired = 'taught': {exc}") from None
    sim.set_q(q_start)
    T_cam_target_reached = inverse(kin.camera_pose_and_jacobian(q_goal)[0]) @ T_world_target
    corners = square_corners(side_m)
    _, Z_reached = project_points(T_cam_target_reached, corners)
    estimated = scenario.controller.depth is DepthChoice.ESTIMATED
    Z_star = (corners @ T_est[:3, :3].T + T_est[:3, 3])[:, 2] if estimated else Z_reached
    truth_px = camera.project(corners @ T_cam_target_reached[:3, :3].T + T_cam_target_reached[:3, 3])
    return s_star, Z_star, T_est, float(np.linalg.norm(corners_px - truth_px, axis=1).max())


def _solve_ik(kin: ArmKinematics, T_world_cam: np.ndarray, seed: np.ndarray, what: str) -> np.ndarray:
    """IK for a camera pose the scenario asks for; an unreachable one names the scenario and the key."""
    try:
        return np.asarray(kin.solve_ik(T_world_cam, seed))
    except UnreachableError as exc:
        raise UnreachableError(f"{what}: {exc}") from None


def _supersample(scenario: Scenario) -> int:
    from vsredund.vision.rendered import SUPERSAMPLE

    return SUPERSAMPLE if scenario.vision.antialiasing is Antialiasing.SUPERSAMPLE else 1


def _start_configuration(scenario: Scenario, kin: ArmKinematics, T_world_target: np.ndarray) -> np.ndarray:
    """[robot] start_joints as given, or IK of [camera] start from [robot] seed (default: the home pose)."""
    robot = scenario.robot
    if robot.start_joints is not None:
        q_start = _joint_vector(scenario, "[robot] start_joints", robot.start_joints, kin.n)
        if not kin.within_limits(q_start):
            raise ScenarioError(
                f"{scenario.label}: [robot] start_joints is outside the joint limits of {scenario.plant}"
            )
        return q_start
    seed = kin.q_home if robot.seed is None else _joint_vector(scenario, "[robot] seed", robot.seed, kin.n)
    return _solve_ik(
        kin,
        T_world_target @ inverse(pose_from_vector(np.array(scenario.camera.start))),
        seed,
        f"{scenario.label}: [camera] start = {list(scenario.camera.start)} cannot be reached by {scenario.plant} "
        f"with the target at {np.round(T_world_target[:3, 3], 4).tolist()} m",
    )


def arm_start(scenario: Scenario) -> tuple[ArmKinematics, np.ndarray, np.ndarray]:
    """The arm's kinematics, its start configuration q_start [rad] and T_world_target (the scene at k = 0)."""
    from vsredund.robot.kinematics import ArmKinematics

    kin = ArmKinematics(scenario.plant.robot)
    pose = scenario.target.pose
    T_world_target = kin.description.T_world_target if pose is None else pose_from_vector(np.array(pose))
    return kin, _start_configuration(scenario, kin, T_world_target), T_world_target


def build_arm(scenario: Scenario) -> ArmBuild:
    """Any arm (its robot folder): Pinocchio kinematics, start by IK (or given joints), its scene, features
    from the chosen source (:data:`FEATURE_SOURCES`), the plant and its secondary tasks."""
    from vsredund.sim.arm_plant import ArmPlant

    kin, q_start, T_world_target = arm_start(scenario)
    corners = square_corners(scenario.target.side_m)
    T_cam_target_goal = pose_from_vector(np.array(scenario.camera.goal))
    s_star, Z_star = desired_features(scenario, T_cam_target_goal, corners)
    if scenario.secondary.joint_velocity is not None:
        _joint_vector(scenario, "[secondary] joint_velocity", scenario.secondary.joint_velocity, kin.n)

    rendered = scenario.features is FeatureSource.RENDERED
    # Every arm run has its MuJoCo scene: the floor, board and self-collision check needs it (pooled, so a
    # process compiles it once; the check costs ~10 µs an iteration, vsredund.sim.mujoco.collisions).
    from vsredund.sim.mujoco import pool
    from vsredund.sim.mujoco.collisions import SceneCollisions

    samples = None
    if rendered:
        # antialiasing of the wrist image: the measured trade-offs are in vision/rendered.py
        from vsredund.vision.rendered import MSAA_SAMPLES

        samples = MSAA_SAMPLES if scenario.vision.antialiasing is Antialiasing.MSAA else 0
    # the process's built arm of this scene when it has one (reset: as if just built), with its GL contexts
    sim = pool.lease(kin.description, offscreen_samples=samples, obstacles=_obstacle_geoms(scenario))
    sim.set_target(T_world_target, scenario.target.side_m)
    inputs = SourceInputs(scenario, kin, sim, corners, T_world_target, T_cam_target_goal, s_star, Z_star, q_start)
    source, s_star, Z_star, camera, taught_error_px = FEATURE_SOURCES[scenario.features](inputs)
    distances = None
    if scenario.obstacles:
        from vsredund.sim.mujoco.distances import ObstacleDistances

        distances = ObstacleDistances(sim)
    plant = ArmPlant(
        kin,
        q_start,
        T_world_target,
        source,
        corners,
        camera,
        mode=scenario.robot.mode,
        sim=sim,
        max_linear_speed=scenario.max_linear_speed,
        max_angular_speed_rad=scenario.max_angular_speed_rad,
        gravity_compensation=scenario.robot.gravity_compensated,
        obstacles=distances,
        occluder=rendered and (scenario.occluder is not None or scenario.vision.occluder_at_s is not None),
        collisions=SceneCollisions(sim),
    )
    pool.give_back_when_collected(plant, sim)  # the plant owns the arm for this run
    tasks = secondary_tasks(scenario, (kin.q_min, kin.q_max))
    return ArmBuild(plant, s_star, Z_star, tasks, taught_error_px, kin)


def _obstacle_geoms(scenario: Scenario) -> list[ObstacleGeom]:
    """The scenario's [[obstacles]] as scene geoms (pose (t [m], θu [deg]) in the world, velocity [m/s])."""
    from vsredund.sim.mujoco.scene import ObstacleGeom

    return [
        ObstacleGeom(
            shape=o.shape.value,
            size_m=o.size,
            T_world_obstacle=pose_from_vector(np.array(o.pose)),
            velocity_world_m_s=(0.0, 0.0, 0.0) if o.velocity is None else (o.velocity[0], o.velocity[1], o.velocity[2]),
        )
        for o in scenario.obstacles
    ]


def _schedule_occluder(scenario: Scenario, sim: MujocoArm, corners: np.ndarray) -> None:
    """The scenario's occluder as a scene event the simulator plays: [occluder] (a disc where the file puts
    it, standing or moving) or [vision] occluder_at (on the line of sight to corner 0)."""
    from vsredund.sim.scene_events import OccluderEntry

    at_s, oc = scenario.vision.occluder_at_s, scenario.occluder
    if oc is not None:
        T_world_disc = pose_from_vector(np.array(oc.pose))
        sim.schedule(
            OccluderEntry(
                round(oc.at_s / scenario.dt_s),
                corners,
                disc=(T_world_disc[:3, 3], T_world_disc[:3, 2], oc.radius),
                velocity_world_m_s=np.zeros(3) if oc.velocity is None else np.array(oc.velocity),
                dt_s=scenario.dt_s,
            )
        )
    elif at_s is not None:
        sim.schedule(OccluderEntry(round(at_s / scenario.dt_s), corners, dt_s=scenario.dt_s))


def _analytic_source(inputs: SourceInputs) -> SourceBuild:
    """Features as the projection of the true pose: no image, no camera intrinsics, s* from the goal pose."""
    from vsredund.sim.arm_plant import AnalyticFeatures

    return SourceBuild(AnalyticFeatures(inputs.corners), inputs.s_star, inputs.Z_star, None, None)


def _rendered_source(inputs: SourceInputs) -> SourceBuild:
    """Features from the rendered wrist image; with a taught s* (and its Z*) when the scenario asks for it."""
    from vsredund.vision.camera import PinholeCamera
    from vsredund.vision.rendered import RenderedFeatures

    scenario, sim, s_star, Z_star = inputs.scenario, inputs.sim, inputs.s_star, inputs.Z_star
    cam = scenario.camera
    camera = PinholeCamera(cam.width_px, cam.height_px, cam.fovy_deg)
    k = _supersample(scenario)
    sim.renderer.prepare(cam.width_px * k, cam.height_px * k)  # the GL context now, not in the first iteration
    T_cam_target_desired = inputs.T_cam_target_goal  # the IPPE prior of the first estimated pose
    taught_error_px = None
    if scenario.vision.desired is DesiredSource.TAUGHT:
        s_star, Z_star, T_cam_target_desired, taught_error_px = _taught_desired(
            scenario, inputs.kin, sim, camera, inputs.T_world_target, inputs.T_cam_target_goal, s_star, inputs.q_start
        )
    vision = scenario.vision
    _schedule_occluder(scenario, sim, inputs.corners)
    source = RenderedFeatures(
        sim,
        camera,
        inputs.corners,
        s_star,
        noise_std_grey=vision.noise_grey_std,
        blur_sigma_px=vision.blur_px,
        side_m=scenario.target.side_m,
        estimate_depth=scenario.controller.depth is DepthChoice.ESTIMATED,
        T_cam_target_prior=T_cam_target_desired,
        supersample=k,
    )
    return SourceBuild(source, s_star, Z_star, camera, taught_error_px)


# The registry of feature sources, one builder per [vision] features: a new source is its builder plus an entry.
FEATURE_SOURCES: dict[FeatureSource, Callable[[SourceInputs], SourceBuild]] = {
    FeatureSource.ANALYTIC: _analytic_source,
    FeatureSource.RENDERED: _rendered_source,
}
