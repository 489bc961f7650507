"""From a validated :class:`Scenario` to a ready :class:`ServoLoop` (plant, controller, desired features): the
one assembly. Every caller (the API, every CLI command, check, sweep workers, the bench, the compiled engine's
lowering) builds its loop with :func:`build_loop`, and what a caller adds (observers, a row sink, its own
secondary tasks, feature task or controller: :class:`Parts`) is composed here, before the loop exists, never
written into a built loop afterwards.

The free camera needs nothing beyond numpy; arm plants import their simulator adapters lazily here, so
`vsredund run` on a free-camera scenario never pays for mujoco, pinocchio or OpenCV.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from vsredund.config import FREE_CAMERA, DepthChoice, DesiredSource, FeatureSource, JointLimitTask, Scenario
from vsredund.config.enums import Antialiasing
from vsredund.control.controller import RedundancyController
from vsredund.control.joint_limits import GradientJointLimitAvoidance, IterativeJointLimitAvoidance
from vsredund.control.obstacles import ObstacleAvoidance
from vsredund.control.occlusion import OcclusionAvoidance
from vsredund.control.secondary import ConstantJointVelocity, ConstantTwist, SecondaryTask
from vsredund.errors import ScenarioError, UnreachableError
from vsredund.plant import Plant
from vsredund.plugins import load_plugin
from vsredund.servo import Controller, ServoLoop, ServoObserver
from vsredund.sim.free_camera import FreeCamera
from vsredund.spatial import inverse, pose_from_vector
from vsredund.trajectory import RowSink
from vsredund.vision.features import DepthMode, project_points, square_corners
from vsredund.vision.tasks import FeatureTask, PointFeatureTask

if TYPE_CHECKING:  # adapters imported lazily below: a free-camera build never loads them
    from vsredund.robot.kinematics import ArmKinematics
    from vsredund.sim.mujoco import MujocoArm
    from vsredund.sim.mujoco.scene import ObstacleGeom
    from vsredund.vision.camera import PinholeCamera
    from vsredund.vision.source import FeatureSource as FeatureSourceContract

__all__ = [
    "FEATURE_SOURCES",
    "NO_PARTS",
    "PLANTS",
    "SECONDARY_TASKS",
    "Parts",
    "arm_start",
    "build_arm_loop",
    "build_loop",
    "depth_mode",
    "secondary_tasks",
]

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
    given by :func:`build_arm_loop`."""
    return [task for build in SECONDARY_TASKS for task in build(scenario, limits)]


def build_loop(scenario: Scenario, parts: Parts = NO_PARTS) -> ServoLoop:
    """A ready loop for `scenario`: plant, point-feature task, controller and its secondary tasks, with the
    caller's `parts` composed in (:class:`Parts`); the plant's builder from :data:`PLANTS`."""
    return PLANTS["arm" if scenario.plant.is_arm else FREE_CAMERA](scenario, parts)


def _free_camera_loop(scenario: Scenario, parts: Parts) -> ServoLoop:
    """The ideal free-flying camera: the state is T_cam_target, the features the projection of the truth."""
    corners = square_corners(scenario.target.side_m)
    s_star, Z_star = _desired_features(scenario, pose_from_vector(np.array(scenario.camera.goal)), corners)
    plant = FreeCamera(
        pose_from_vector(np.array(scenario.camera.start)),
        corners,
        max_linear_speed=scenario.max_linear_speed,
        max_angular_speed_rad=scenario.max_angular_speed_rad,
    )
    return _servo_loop(scenario, parts, plant, s_star, Z_star, secondary_tasks(scenario))


def _desired_features(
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
    taught: dict[str, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``[vision] desired = "taught"``: IK to the goal camera pose, render there, detect: s* from the image.

    Z* (for the "desired"/"mean" matrices) comes from the pose reached at the goal configuration, or from
    the pose estimated on the taught corners when the depth is estimated. ``taught`` gets the taught corners'
    error against the analytic projection [px] (``taught_error_px``, which the point task reports)."""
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
    taught["taught_error_px"] = float(np.linalg.norm(corners_px - truth_px, axis=1).max())
    return s_star, Z_star, T_est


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


def build_arm_loop(scenario: Scenario, parts: Parts = NO_PARTS) -> ServoLoop:
    """Panda / UR5: Pinocchio kinematics, start by IK (or given joints), features from the chosen source."""
    from vsredund.sim.arm_plant import ArmPlant

    kin, q_start, T_world_target = arm_start(scenario)
    corners = square_corners(scenario.target.side_m)
    T_cam_target_goal = pose_from_vector(np.array(scenario.camera.goal))
    s_star, Z_star = _desired_features(scenario, T_cam_target_goal, corners)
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
    taught: dict[str, float] = {}
    source, s_star, Z_star, camera = FEATURE_SOURCES[scenario.features](
        scenario, kin, sim, corners, T_world_target, T_cam_target_goal, s_star, Z_star, q_start, taught
    )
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
    return _servo_loop(scenario, parts, plant, s_star, Z_star, tasks, taught.get("taught_error_px"), kin)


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


def _analytic_source(
    scenario: Scenario,
    kin: ArmKinematics,
    sim: MujocoArm,
    corners: np.ndarray,
    T_world_target: np.ndarray,
    T_cam_target_goal: np.ndarray,
    s_star: np.ndarray,
    Z_star: np.ndarray,
    q_start: np.ndarray,
    taught: dict[str, float],
) -> tuple[FeatureSourceContract, np.ndarray, np.ndarray, PinholeCamera | None]:
    """Features as the projection of the true pose: no image, no camera intrinsics, s* from the goal pose."""
    from vsredund.sim.arm_plant import AnalyticFeatures

    return AnalyticFeatures(corners), s_star, Z_star, None


def _rendered_source(
    scenario: Scenario,
    kin: ArmKinematics,
    sim: MujocoArm,
    corners: np.ndarray,
    T_world_target: np.ndarray,
    T_cam_target_goal: np.ndarray,
    s_star: np.ndarray,
    Z_star: np.ndarray,
    q_start: np.ndarray,
    taught: dict[str, float],
) -> tuple[FeatureSourceContract, np.ndarray, np.ndarray, PinholeCamera | None]:
    """Features from the rendered wrist image; with a taught s* (and its Z*) when the scenario asks for it."""
    from vsredund.vision.camera import PinholeCamera
    from vsredund.vision.rendered import RenderedFeatures

    cam = scenario.camera
    camera = PinholeCamera(cam.width_px, cam.height_px, cam.fovy_deg)
    k = _supersample(scenario)
    sim.renderer.prepare(cam.width_px * k, cam.height_px * k)  # the GL context now, not in the first iteration
    T_cam_target_desired = T_cam_target_goal  # the IPPE prior of the first estimated pose
    if scenario.vision.desired is DesiredSource.TAUGHT:
        s_star, Z_star, T_cam_target_desired = _taught_desired(
            scenario, kin, sim, camera, T_world_target, T_cam_target_goal, s_star, q_start, taught
        )
    vision = scenario.vision
    _schedule_occluder(scenario, sim, corners)
    source = RenderedFeatures(
        sim,
        camera,
        corners,
        s_star,
        noise_std_grey=vision.noise_grey_std,
        blur_sigma_px=vision.blur_px,
        side_m=scenario.target.side_m,
        estimate_depth=scenario.controller.depth is DepthChoice.ESTIMATED,
        T_cam_target_prior=T_cam_target_desired,
        supersample=k,
    )
    return source, s_star, Z_star, camera


# The registries of the assembly: a plant builder per kind of plant (every arm is one kind, its robot being
# data), a feature source per [vision] features. A new kind is its builder plus one entry here.
PLANTS: dict[str, Callable[[Scenario, Parts], ServoLoop]] = {FREE_CAMERA: _free_camera_loop, "arm": build_arm_loop}
FEATURE_SOURCES = {FeatureSource.ANALYTIC: _analytic_source, FeatureSource.RENDERED: _rendered_source}
