"""MujocoArm: the one object owning the compiled model and the MjData of an arm's scene.

It compiles :func:`vsredund.sim.mujoco.scene.build_scene`'s spec, resolves every id once, keeps the
velocity-servo gains at the current inertia, and offers plain arrays to the callers: joint state, camera
and target poses, the occluder, contacts, physics steps, warnings, and the wrist and outside images (through one
:class:`vsredund.sim.mujoco.render.ArmRenderer`). ``camera_pose()`` is T_world_cam in the VISION
convention (x right, y down, z forward); ``mujoco_camera_pose()`` is the OpenGL one MuJoCo renders with.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from vsredund.errors import ModelError
from vsredund.robot.description import RobotDescription, load_description
from vsredund.sim.mujoco.render import ArmRenderer
from vsredund.sim.mujoco.rotations import quat_from_rotation, rotation_from_quat
from vsredund.sim.mujoco.scene import (
    CAMERA_SITE,
    OCCLUDER_BODY,
    OCCLUDER_GEOM,
    OCCLUDER_HALF_THICKNESS_M,
    OCCLUDER_PARKED_POS,
    OUTSIDE_CAMERA,
    ROBOT_PREFIX,
    TARGET_BODY,
    TARGET_PLATE,
    TARGET_SQUARE,
    WRIST_CAMERA,
    ObstacleGeom,
    build_scene,
)
from vsredund.sim.scene_events import OccluderEntry, OccluderWorld
from vsredund.spatial import inverse

__all__ = ["MujocoArm", "StepResult"]

_PLATE_PER_SIDE = 3.0  # the white plate is 3 × the square's side: a white margin of one side all round
_SQUARE_HALF_THICKNESS_M = 0.0005  # protrudes 0.25 mm from both faces of the plate
_PLATE_HALF_THICKNESS_M = 0.00025


@dataclass(frozen=True)
class StepResult:
    """State after one control period of :meth:`MujocoArm.step_dynamic`, and how hard the motors worked."""

    q: NDArray[np.float64]  # [rad]
    qdot: NDArray[np.float64]  # [rad/s]
    torque_saturated: NDArray[np.bool_]  # per joint: the motor torque hit its limit in at least one physics step
    peak_torque_demand_ratio: float  # max over joints and physics steps of |τ demanded| / τ_max (> 1: clipped)


class MujocoArm:
    """The MuJoCo plant of one arm: kinematic set-up, rendering, and velocity-servoed physics.

    ``servo_time_constant_s`` sets each joint's velocity-servo gain kv_i = M_ii(q)/τ, recomputed at the start
    of every control period (:meth:`step_dynamic`), so every joint reaches a new commanded q̇ in a few τ
    whatever the configuration's inertia. The motor torque of joint i is its servo's plus the feed-forward
    torque the controller gives (model-based gravity compensation), the sum clipped to the URDF's effort
    limit, as a real arm's torque-limited joint-velocity interface. ``pretty`` and ``offscreen_samples`` are
    the render settings of :class:`vsredund.sim.mujoco.render.ArmRenderer`.

    Stability over the workspace: the scenes integrate with ``implicitfast``, which treats the servo's
    −kv·q̇ implicitly, so the velocity error of a period without load evolves as
    (M + h·Kv)⁻¹·M per physics step h: for M and Kv = diag(M)/τ symmetric positive definite its eigenvalues
    lie in (0, 1) at every configuration (tests/sim/test_mujoco_arm.py checks it over random q).
    """

    def __init__(
        self,
        description: RobotDescription | str,
        *,
        physics_dt_s: float = 0.001,
        servo_time_constant_s: float = 0.005,
        pretty: bool = False,
        offscreen_samples: int | None = None,
        obstacles: Sequence[ObstacleGeom] = (),
    ) -> None:
        desc = load_description(description) if isinstance(description, str) else description
        self.description = desc
        self.obstacles = tuple(obstacles)  # geoms of the scene; sim/mujoco/distances.py queries them
        spec = build_scene(desc, physics_dt_s=physics_dt_s, obstacles=self.obstacles)
        try:
            self.model = spec.compile()
        except ValueError as exc:
            raise ModelError(f"MuJoCo cannot compile {desc.name}: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.joint_names: tuple[str, ...] = tuple(
            name.removeprefix(ROBOT_PREFIX) for name in (m.joint(j).name for j in range(m.njnt))
        )
        self.n: int = len(self.joint_names)
        if m.nq != self.n or m.nv != self.n or m.nu != self.n:
            raise ModelError(
                f"{desc.name}: MuJoCo model has nq={m.nq}, nv={m.nv}, nu={m.nu}, expected {self.n} servoed hinges"
            )
        self.physics_dt_s = float(m.opt.timestep)
        self._scene_events: list[OccluderEntry] = []  # what the scenario's script does in the scene (play_scene)
        self._resolve_ids()
        self.effort_limit_Nm: NDArray[np.float64] = m.actuator_forcerange[: self.n, 1].copy()
        self.servo_time_constant_s = float(servo_time_constant_s)
        self.set_q(desc.q_home)
        self.kv: NDArray[np.float64] = self._update_servo_gains()
        self.pretty = pretty
        self.renderer = ArmRenderer(
            m,
            self.data,
            wrist_camera_id=self._wrist_cam_id,
            outside_camera_id=self._outside_cam_id,
            pretty=pretty,
            offscreen_samples=offscreen_samples,
        )
        self.set_target(desc.T_world_target, desc.target_side_m)
        # What reset() puts back: every writable array of the model as built (a run changes the servo gains, the
        # target's and the occluder's sizes, the wrist's fovy). The views stay valid: MuJoCo never reallocates.
        self._model_arrays: dict[str, NDArray[np.generic]] = {
            name: value
            for name in dir(m)
            if isinstance(value := getattr(m, name), np.ndarray) and value.flags.writeable
        }
        self._model_as_built = {name: array.copy() for name, array in self._model_arrays.items()}

    def reset(self) -> None:
        """Back to the state of a fresh build of the same arguments — the model's arrays as built, MjData reset
        (time, warm start, warnings, mocap poses), the arm at home, the default target — keeping the compiled
        model and the GL contexts, so that a process running many scenarios builds them once
        (:mod:`vsredund.sim.mujoco.pool`)."""
        for name, array in self._model_arrays.items():
            array[...] = self._model_as_built[name]
        mujoco.mj_resetData(self.model, self.data)
        self._scene_events.clear()
        self.set_q(self.description.q_home)
        self.kv = self._update_servo_gains()
        self.set_target(self.description.T_world_target, self.description.target_side_m)

    def _resolve_ids(self) -> None:
        """Every id the methods use, looked up by name once; scene.xml's names are checked here."""
        m, scene_path = self.model, self.description.scene_path

        def find(kind: mujoco.mjtObj, name: str) -> int:
            return int(mujoco.mj_name2id(m, kind, name))

        self._site_id = find(mujoco.mjtObj.mjOBJ_SITE, CAMERA_SITE)
        self._wrist_cam_id = find(mujoco.mjtObj.mjOBJ_CAMERA, WRIST_CAMERA)
        self._outside_cam_id = find(mujoco.mjtObj.mjOBJ_CAMERA, OUTSIDE_CAMERA)
        target_body = find(mujoco.mjtObj.mjOBJ_BODY, TARGET_BODY)
        self._square_id = find(mujoco.mjtObj.mjOBJ_GEOM, TARGET_SQUARE)
        self._plate_id = find(mujoco.mjtObj.mjOBJ_GEOM, TARGET_PLATE)
        if min(self._outside_cam_id, target_body, self._square_id, self._plate_id) < 0:
            raise ModelError(
                f"{scene_path}: needs a camera {OUTSIDE_CAMERA!r} and a mocap body {TARGET_BODY!r} "
                f"with geoms {TARGET_SQUARE!r} and {TARGET_PLATE!r}"
            )
        self._target_mocap = int(m.body_mocapid[target_body])
        if self._target_mocap < 0:
            raise ModelError(f"{scene_path}: body {TARGET_BODY!r} must be mocap='true'")
        self._occluder_mocap = int(m.body_mocapid[find(mujoco.mjtObj.mjOBJ_BODY, OCCLUDER_BODY)])
        self._occluder_geom = find(mujoco.mjtObj.mjOBJ_GEOM, OCCLUDER_GEOM)

    def _update_servo_gains(self) -> NDArray[np.float64]:
        """Velocity servo gains from the joint-space inertia at the current q: kv_i = M_ii(q) / τ [N·m·s/rad]."""
        M = np.zeros((self.n, self.n))
        mujoco.mj_fullM(self.model, self.data, M)
        kv = np.diag(M) / self.servo_time_constant_s
        self.model.actuator_gainprm[: self.n, 0] = kv
        self.model.actuator_biasprm[: self.n, 2] = -kv
        return kv

    def joint_inertia(self) -> NDArray[np.float64]:
        """M(q), n×n [kg·m²] at the current q (MuJoCo's own mass matrix)."""
        M = np.zeros((self.n, self.n))
        mujoco.mj_fullM(self.model, self.data, M)
        return M

    def contacts(self) -> list[tuple[str, str]]:
        """The (body, body) pairs in contact at the current q, MuJoCo names without the robot prefix."""
        m, d = self.model, self.data

        def body(geom: int) -> str:
            return str(m.body(int(m.geom_bodyid[geom])).name).removeprefix(ROBOT_PREFIX)

        return [(body(c.geom[0]), body(c.geom[1])) for c in d.contact[: d.ncon]]

    # --- state -----------------------------------------------------------------------------------------

    @property
    def q(self) -> NDArray[np.float64]:
        return self.data.qpos[: self.n].copy()

    @property
    def qdot(self) -> NDArray[np.float64]:
        return self.data.qvel[: self.n].copy()

    def set_q(self, q: NDArray[np.float64]) -> None:
        """Place the arm at q [rad] at rest (q̇ = 0, servo commands 0) and update all derived quantities."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (self.n,):
            raise ValueError(f"q must have {self.n} components for {self.description.name}, got {q.shape}")
        self.data.qpos[: self.n] = q
        self.data.qvel[:] = 0.0
        self.data.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_target(self, T_world_target: NDArray[np.float64], side_m: float) -> None:
        """Pose of the board (square centred on its origin, in its x-y plane) and side of the black square."""
        if not side_m > 0:
            raise ValueError(f"target side must be positive, got {side_m} m")
        m = self.model
        self.data.mocap_pos[self._target_mocap] = T_world_target[:3, 3]
        self.data.mocap_quat[self._target_mocap] = quat_from_rotation(T_world_target[:3, :3])
        half = side_m / 2.0
        m.geom_size[self._square_id] = (half, half, _SQUARE_HALF_THICKNESS_M)
        plate_half = _PLATE_PER_SIDE * half
        m.geom_size[self._plate_id] = (plate_half, plate_half, _PLATE_HALF_THICKNESS_M)
        for gid in (self._square_id, self._plate_id):
            m.geom_rbound[gid] = float(np.linalg.norm(m.geom_size[gid]))
        self.target_side_m = float(side_m)
        mujoco.mj_forward(m, self.data)

    def place_occluder(
        self, center_world: NDArray[np.float64], normal_world: NDArray[np.float64], radius_m: float
    ) -> None:
        """Put the occluder disc (dark, ``radius_m``) at ``center_world`` [m], its face normal to ``normal_world``."""
        if not radius_m > 0:
            raise ValueError(f"occluder radius must be positive, got {radius_m} m")
        z = np.asarray(normal_world, dtype=np.float64)
        z = z / np.linalg.norm(z)
        x = np.cross([0.0, 0.0, 1.0] if abs(z[2]) < 0.9 else [1.0, 0.0, 0.0], z)
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        self.data.mocap_pos[self._occluder_mocap] = center_world
        self.data.mocap_quat[self._occluder_mocap] = quat_from_rotation(R)
        self.model.geom_size[self._occluder_geom] = (radius_m, OCCLUDER_HALF_THICKNESS_M, 0.0)
        self.model.geom_rbound[self._occluder_geom] = float(np.hypot(radius_m, OCCLUDER_HALF_THICKNESS_M))
        mujoco.mj_kinematics(self.model, self.data)  # the mocap pose reaches the geom (the state is untouched)

    def schedule(self, event: OccluderEntry) -> None:
        """A scene event of this run, played by :meth:`play_scene` (cleared by :meth:`reset`)."""
        self._scene_events.append(event)

    def play_scene(self, frame: int, T_cam_target: NDArray[np.float64]) -> None:
        """The scene events at `frame` (one per control period), with the target's true pose in the camera."""
        for event in self._scene_events:
            event.play(self, frame, T_cam_target)

    @property
    def occluder_world(self) -> OccluderWorld | None:
        """The occluder disc where an event put it: (centre [m], radius [m], velocity [m/s]) in the world."""
        return next((e.world for e in self._scene_events if e.world is not None), None)

    def hide_occluder(self) -> None:
        """Park the occluder back out of sight (its default)."""
        self.data.mocap_pos[self._occluder_mocap] = OCCLUDER_PARKED_POS
        self.data.mocap_quat[self._occluder_mocap] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mj_kinematics(self.model, self.data)

    def camera_pose(self) -> NDArray[np.float64]:
        """T_world_cam, vision convention (x right, y down, z forward), at the current state."""
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[self._site_id].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[self._site_id]
        return T

    def mujoco_camera_pose(self) -> NDArray[np.float64]:
        """T_world_mjcam of the rendering camera (OpenGL convention: looks along −z, y up)."""
        T = np.eye(4)
        T[:3, :3] = self.data.cam_xmat[self._wrist_cam_id].reshape(3, 3)
        T[:3, 3] = self.data.cam_xpos[self._wrist_cam_id]
        return T

    def T_cam_target(self) -> NDArray[np.float64]:
        """The target board's pose in the (vision) camera frame: what an ideal pose sensor would report."""
        T_world_target = np.eye(4)
        T_world_target[:3, :3] = rotation_from_quat(self.data.mocap_quat[self._target_mocap])
        T_world_target[:3, 3] = self.data.mocap_pos[self._target_mocap]
        return inverse(self.camera_pose()) @ T_world_target

    # --- physics ---------------------------------------------------------------------------------------

    def step_dynamic(
        self,
        qdot_cmd: NDArray[np.float64],
        dt_s: float,
        feedforward_Nm: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
    ) -> StepResult:
        """Hold the commanded joint velocity for one control period: round(dt_s / physics_dt_s) steps.

        The servo gains are set from M(q) at the period's start. ``feedforward_Nm(q)`` (e.g. the gravity
        torque g(q) of a model) is evaluated at every physics step, as a joint controller's inner loop would,
        and enters each actuator as its constant bias, so servo + feed-forward is clipped to the effort limit
        together. None: no feed-forward (the arm then carries its own weight through the servos' error).
        """
        n_steps = round(dt_s / self.physics_dt_s)
        if n_steps < 1 or abs(n_steps * self.physics_dt_s - dt_s) > 1e-9:
            raise ValueError(
                f"control period dt_s={dt_s} must be a positive multiple of the physics step {self.physics_dt_s} s"
            )
        m, d, n = self.model, self.data, self.n
        self.kv = self._update_servo_gains()
        self.command_velocity(qdot_cmd)
        bias = m.actuator_biasprm[:n, 0]  # a view: writing it changes the model's constant actuator term
        limit = self.effort_limit_Nm
        saturated = np.zeros(n, dtype=bool)
        peak_ratio = 0.0
        for _ in range(n_steps):
            bias[:] = 0.0 if feedforward_Nm is None else feedforward_Nm(d.qpos[:n])
            mujoco.mj_step(m, d)
            # actuator_velocity is the q̇ the step's forces were computed with; actuator_force is after clipping.
            demand = self.kv * (d.ctrl[:n] - d.actuator_velocity[:n]) + bias
            peak_ratio = max(peak_ratio, float(np.max(np.abs(demand) / limit)))
            saturated |= np.abs(d.actuator_force[:n]) >= limit
        # mj_step leaves poses, M and contacts at the last step's start: bring them to the returned state, so
        # camera_pose(), contacts(), the images and the next period's gains are those of q_{k+1}.
        mujoco.mj_forward(m, d)
        return StepResult(q=self.q, qdot=self.qdot, torque_saturated=saturated, peak_torque_demand_ratio=peak_ratio)

    def command_velocity(self, qdot_cmd: NDArray[np.float64]) -> None:
        """Set the joint-velocity servos' command without stepping (e.g. zero on a safe stop)."""
        self.data.ctrl[: self.n] = qdot_cmd

    def warning_counts(self) -> dict[str, int]:
        """MuJoCo warnings raised since construction (or :meth:`clear_warnings`), by name; {} when clean."""
        return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(self.data.warning) if w.number > 0}

    def clear_warnings(self) -> None:
        for w in self.data.warning:
            w.number = 0

    # --- rendering -------------------------------------------------------------------------------------

    def render_wrist(self, fovy_deg: float, width: int, height: int) -> NDArray[np.uint8]:
        """The wrist camera's image (uint8 RGB, height×width×3, row 0 at the top)."""
        return self.renderer.wrist(fovy_deg, width, height)

    def render_outside(self, width: int = 640, height: int = 480) -> NDArray[np.uint8]:
        """A view of arm and target from scene.xml's fixed camera ``outside`` (uint8 RGB, H×W×3)."""
        return self.renderer.outside(width, height)

    def close(self) -> None:
        """Free the GL contexts now rather than at garbage collection."""
        self.renderer.close()

    def __enter__(self) -> MujocoArm:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()
