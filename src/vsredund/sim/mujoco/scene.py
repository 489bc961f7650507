"""The scene of one arm as an MjSpec: models/<name>/scene.xml plus the robot, its camera and the occluder.

The robot is the SAME URDF as :class:`vsredund.robot.ArmKinematics` reads (example-robot-data), compiled
with MjSpec, with the SAME camera mount (models/<name>/robot.toml), attached at the world origin of
scene.xml (floor, lights, target board, outside camera). Nothing here holds state: :func:`build_scene`
returns a spec, and :class:`vsredund.sim.mujoco.simulator.MujocoArm` compiles it and owns the MjData.

Frames. The site ``camera`` sits at T_flange_cam in the VISION convention (x right, y down, z forward), so
its pose compares directly with Pinocchio's. MuJoCo cameras look along −z with y up (OpenGL), so the
rendering camera ``wrist`` on the same body is the vision frame turned by π about its x axis:
R_flange_mjcam = R_flange_cam · Rx(π), Rx(π) = diag(1,−1,−1).

Physics, as a real arm has it: contacts are on (the floor, the target board, the arm's own links); links
joined by a joint never collide (MuJoCo's parent filter, enforced here: the URDF's adjacent collision meshes
overlap at every joint); the occluder is a visual stimulus and collides with nothing. No body is gravity
compensated by MuJoCo: gravity is the controller's business (model-based, MujocoArm.step_dynamic). Each
joint's velocity servo is force-limited to the URDF's effort limit. The gripper joints named in
``locked_joints`` are welded, as in Pinocchio's reduced model.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from vsredund.errors import ModelError
from vsredund.robot.description import RobotDescription
from vsredund.robot.paths import URDF_PACKAGE_PREFIX, example_robot_data_dir
from vsredund.sim.mujoco.rotations import quat_from_rotation, rotation_from_quat
from vsredund.spatial import pose_matrix, rotation_from_thetau
from vsredund.vision.camera import R_VISION_MJCAM

__all__ = [
    "CAMERA_SITE",
    "HOME_KEY",
    "OBSTACLE_BODY",
    "OBSTACLE_GEOM",
    "OCCLUDER_BODY",
    "OCCLUDER_GEOM",
    "OCCLUDER_HALF_THICKNESS_M",
    "OCCLUDER_PARKED_POS",
    "OUTSIDE_CAMERA",
    "ROBOT_PREFIX",
    "TARGET_BODY",
    "TARGET_PLATE",
    "TARGET_SQUARE",
    "WRIST_CAMERA",
    "ObstacleGeom",
    "build_scene",
]

WRIST_CAMERA = "wrist"  # MuJoCo camera (OpenGL convention) used for rendering
CAMERA_SITE = "camera"  # site at the vision-convention camera frame, read by MujocoArm.camera_pose()
OUTSIDE_CAMERA = "outside"  # fixed camera of scene.xml
TARGET_BODY, TARGET_SQUARE, TARGET_PLATE = "target", "target_square", "target_plate"  # of scene.xml
ROBOT_PREFIX = "robot/"  # MuJoCo names of the URDF's bodies and joints: "robot/panda_hand", …
HOME_KEY = "home"  # keyframe: q_home at rest, servo commands 0

OCCLUDER_BODY, OCCLUDER_GEOM = "occluder", "occluder_disc"  # a mocap disc, parked out of sight by default
# The occluder (a dark disc, e.g. a hand or a tool passing by) waits 10 cm below the floor, where no camera
# sees it, until MujocoArm.place_occluder() moves it; it collides with nothing. Not
# farther: the compiled model's extent (hence the renderer's near plane, znear × extent) would grow with it.
OCCLUDER_PARKED_POS = (0.0, 0.0, -0.1)
OCCLUDER_HALF_THICKNESS_M = 0.001
_OCCLUDER_RADIUS_M = 0.02  # until place_occluder() sets the one it needs
_OCCLUDER_RGBA = (0.08, 0.08, 0.09, 1.0)
_ROBOT_RGBA = (0.82, 0.83, 0.86, 1.0)
_HOUSING_RGBA = (0.12, 0.12, 0.14, 1.0)
_HOUSING_HALF_SIZE_M = (0.02, 0.015, 0.015)  # a small camera body drawn just behind the optical centre
_CAMERA_SITE_RADIUS_M = 0.005
# Placeholder gain of the velocity servos: the real kv_i = M_ii(q)/τ needs the compiled model and a state,
# so MujocoArm writes it after compiling (and at every control period).
_PLACEHOLDER_KV = 1.0


OBSTACLE_BODY, OBSTACLE_GEOM = "obstacle_{}", "obstacle_{}_geom"  # per [[obstacles]] entry, by index
_OBSTACLE_RGBA = (0.85, 0.35, 0.2, 1.0)
_OBSTACLE_TYPES = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
}


@dataclass(frozen=True)
class ObstacleGeom:
    """One obstacle of the scene: a mocap body (so that it can move) with one geom of MuJoCo's ``shape``."""

    shape: str  # "sphere" | "box" | "capsule"
    size_m: tuple[float, ...]  # MuJoCo's size of that type: radius / half-sizes / (radius, half-length)
    T_world_obstacle: np.ndarray  # 4×4, at t = 0
    velocity_world_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)  # constant translation


def build_scene(
    desc: RobotDescription, *, physics_dt_s: float, obstacles: Sequence[ObstacleGeom] = ()
) -> mujoco.MjSpec:
    """The arm of ``desc`` in its scene.xml, with wrist camera, occluder, obstacles, velocity servos and a home key.

    One velocity actuator ``<joint>_velocity`` per robot joint, in URDF order, its force limited to the
    joint's URDF effort limit (MuJoCo's URDF import puts ``<limit effort>`` in the joint's actfrcrange);
    contacts on, adjacent links excluded; no MuJoCo gravity compensation; time step ``physics_dt_s``.
    """
    try:
        scene = mujoco.MjSpec.from_file(str(desc.scene_path))
    except ValueError as exc:
        raise ModelError(f"MuJoCo cannot parse {desc.scene_path}: {exc}") from exc
    robot = _robot_spec(desc)
    body_names = [b.name for b in robot.bodies if b.name != "world"]
    joint_names = [j.name for j in robot.joints]
    # A non-empty prefix keeps MuJoCo from warning; names are the URDF names behind ROBOT_PREFIX.
    scene.worldbody.add_frame().attach_body(robot.worldbody.first_body(), ROBOT_PREFIX, "")
    for name in body_names:
        body = scene.body(ROBOT_PREFIX + name)
        for geom in body.geoms:
            geom.rgba = _ROBOT_RGBA
    _add_wrist_camera(scene, desc)
    for name in joint_names:
        effort_Nm = _effort_limit_Nm(desc, scene.joint(ROBOT_PREFIX + name))
        act = scene.add_actuator(name=f"{name}_velocity", target=ROBOT_PREFIX + name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=_PLACEHOLDER_KV)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-effort_Nm, effort_Nm]
    _add_occluder(scene)
    for i, obstacle in enumerate(obstacles):
        _add_obstacle(scene, i, obstacle)
    scene.add_key(name=HOME_KEY, qpos=desc.q_home, ctrl=np.zeros(len(joint_names)))
    # Contacts on, and the parent filter on whatever scene.xml says: without it every joint is a contact.
    scene.option.disableflags &= ~(
        int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
    )
    scene.option.timestep = physics_dt_s
    return scene


def _add_wrist_camera(scene: mujoco.MjSpec, desc: RobotDescription) -> None:
    """Site ``camera`` (vision convention) and camera ``wrist`` (OpenGL) at T_flange_cam, and a housing."""
    flange = scene.body(ROBOT_PREFIX + desc.flange_frame)
    if flange is None:
        raise ModelError(f"{desc.source}: key 'flange_frame': no body {desc.flange_frame!r} in {desc.urdf_path.name}")
    R_flange_cam, t_flange_cam = desc.T_flange_cam[:3, :3], desc.T_flange_cam[:3, 3]
    quat_flange_cam = quat_from_rotation(R_flange_cam)
    flange.add_site(name=CAMERA_SITE, pos=t_flange_cam, quat=quat_flange_cam, size=[_CAMERA_SITE_RADIUS_M, 0, 0])
    flange.add_camera(name=WRIST_CAMERA, pos=t_flange_cam, quat=quat_from_rotation(R_flange_cam @ R_VISION_MJCAM))
    housing_center = t_flange_cam - R_flange_cam @ np.array([0.0, 0.0, _HOUSING_HALF_SIZE_M[2]])
    flange.add_geom(
        name="camera_housing",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=_HOUSING_HALF_SIZE_M,
        pos=housing_center,
        quat=quat_flange_cam,
        rgba=_HOUSING_RGBA,
        mass=0.0,
    )


def _add_occluder(scene: mujoco.MjSpec) -> None:
    occluder = scene.worldbody.add_body(name=OCCLUDER_BODY, mocap=True, pos=OCCLUDER_PARKED_POS)
    occluder.add_geom(
        name=OCCLUDER_GEOM,
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[_OCCLUDER_RADIUS_M, OCCLUDER_HALF_THICKNESS_M, 0.0],
        rgba=_OCCLUDER_RGBA,
        mass=0.0,
        contype=0,  # a hand or tool passing by in the image, not an obstacle
        conaffinity=0,
    )


def _effort_limit_Nm(desc: RobotDescription, joint: mujoco.MjsJoint) -> float:
    """|τ|max [N·m] of a joint, from the URDF's ``<limit effort>`` (as MuJoCo's URDF import stores it)."""
    low, high = (float(v) for v in joint.actfrcrange)
    if not (high > 0 and low == -high):
        raise ModelError(
            f"{desc.urdf_path.name}: joint {joint.name!r} needs a positive <limit effort=...> (got [{low}, {high}] N·m)"
        )
    return high


def _add_obstacle(scene: mujoco.MjSpec, index: int, obstacle: ObstacleGeom) -> None:
    """A mocap body at the obstacle's pose (moved by ObstacleDistances when it has a velocity)."""
    kind = _OBSTACLE_TYPES.get(obstacle.shape)
    if kind is None:
        known = ", ".join(_OBSTACLE_TYPES)
        raise ValueError(f"obstacle #{index}: shape must be one of {known}, got {obstacle.shape!r}")
    T = np.asarray(obstacle.T_world_obstacle, dtype=np.float64)
    body = scene.worldbody.add_body(
        name=OBSTACLE_BODY.format(index), mocap=True, pos=T[:3, 3], quat=quat_from_rotation(T[:3, :3])
    )
    size = [*obstacle.size_m, 0.0, 0.0][:3]
    body.add_geom(name=OBSTACLE_GEOM.format(index), type=kind, size=size, rgba=_OBSTACLE_RGBA, mass=0.0)


def _robot_spec(desc: RobotDescription) -> mujoco.MjSpec:
    """The URDF as an MjSpec: package:// paths resolved in place, relative ones from the URDF's folder, .dae
    visuals dropped (MuJoCo cannot read them; the stl collision meshes are drawn instead), fixed links kept as
    bodies (the flange must survive).
    """
    text = desc.urdf_path.read_text()
    text = text.replace(URDF_PACKAGE_PREFIX, f"{example_robot_data_dir()}/")
    # meshdir: a robot folder's own URDF may name its meshes relative to itself (the string has no file)
    mujoco_ext = (
        f'<mujoco><compiler fusestatic="false" discardvisual="true" strippath="false" '
        f'meshdir="{desc.urdf_path.parent}/"/></mujoco>'
    )
    text, count = re.subn(r"(<robot\b[^>]*>)", rf"\1{mujoco_ext}", text, count=1)
    if count != 1:
        raise ModelError(f"{desc.urdf_path}: no <robot> element")
    try:
        spec = mujoco.MjSpec.from_string(text)
    except ValueError as exc:
        raise ModelError(f"MuJoCo cannot parse {desc.urdf_path}: {exc}") from exc
    for name, value in desc.locked_joints:
        _weld_joint(spec, desc, name, value)
    if desc.servo_compensates_friction:  # robot.toml: the joint-velocity interface cancels them
        for joint in spec.joints:
            joint.damping[:] = 0.0
            joint.frictionloss = 0.0
    return spec


def _weld_joint(spec: mujoco.MjSpec, desc: RobotDescription, name: str, value: float) -> None:
    """Remove a joint, freezing its body at ``value`` (as pin.buildReducedModel does)."""
    joint = spec.joint(name)
    if joint is None:
        raise ModelError(f"{desc.source}: key 'locked_joints.{name}': no such joint in {desc.urdf_path.name}")
    body = joint.parent
    axis = np.asarray(joint.axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    anchor = np.asarray(joint.pos, dtype=np.float64)
    if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
        T_joint = pose_matrix(np.eye(3), axis * value)
    elif joint.type == mujoco.mjtJoint.mjJNT_HINGE:
        R = rotation_from_thetau(axis * value)
        T_joint = pose_matrix(R, anchor - R @ anchor)  # rotation about the joint anchor
    else:
        raise ModelError(f"{desc.source}: key 'locked_joints.{name}': only hinge and slide joints can be locked")
    T_parent_body = pose_matrix(rotation_from_quat(body.quat), np.asarray(body.pos)) @ T_joint
    body.pos, body.quat = T_parent_body[:3, 3], quat_from_rotation(T_parent_body[:3, :3])
    spec.delete(joint)
