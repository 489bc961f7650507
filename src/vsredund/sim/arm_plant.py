"""An arm with a wrist camera as a servo plant, at joint-velocity level.

Kinematics (camera pose, J_cam) always come from Pinocchio (:class:`vsredund.robot.ArmKinematics`);
the plant integrates q in one of two modes:

- ``kinematic``: q ← q + q̇·dt, exact for a joint velocity held over the period; no physics.
- ``dynamic``: MuJoCo physics (:class:`vsredund.sim.mujoco.MujocoArm`): torque-limited joint-velocity
  servos tracking q̇ over the period, as a robot's low-level velocity controller would, with contacts, and
  (unless ``gravity_compensation=False``) Pinocchio's gravity torque g(q) fed forward at every physics step.
  Torque saturation is counted (``torque_saturated_iterations``, ``peak_torque_demand_ratio`` in report()).

What :meth:`ArmPlant.apply` reports as applied. Kinematic mode: q̇ and the twist J_cam(q_k)·q̇ of the
command (the camera's velocity at the start of the period). Dynamic mode: what the arm did over the period,
the mean joint velocity (q_{k+1} − q_k)/dt and the constant camera twist that moves T_world_cam(q_k) to
T_world_cam(q_{k+1}) in dt, log(T_cam(k)⁻¹·T_cam(k+1))/dt (SE(3) log, camera frame, (v, ω)).

Where the features come from is a separate :class:`FeatureSource` (analytic projection here, rendered
images + corner detection in :mod:`vsredund.vision`), so the measurement step can be swapped.

Safety, enforced here and recorded: the joint-velocity limits of the URDF and the scenario's optional bounds
on the camera twist J_cam q̇ (``max_linear_speed`` / ``max_angular_speed``, as on the free camera) are met by
one factor scaling the whole q̇ (its direction kept; the smaller of the two factors meets both, the twist
being linear in q̇; recorded as ``saturation_scale``); a command that would take a joint past a position
limit within the period is never applied — the run stops with the joint's name and limit. With obstacles
(``obstacles``, MuJoCo's distance queries), every measurement carries the robot–obstacle distances and their
Jacobians (:class:`vsredund.control.secondary.Proximity`), and a command after which a robot geom would touch
an obstacle (distance ≤ 0) is never applied either: the run stops naming the link and the obstacle. The same
holds for the arm's own world (:class:`vsredund.sim.mujoco.collisions.SceneCollisions`, on every arm run): a
start, or a command after which, a link or the camera is below the floor, in the target board or in another
link of the arm stops the run with the two named (dynamic mode: detected after the period, physics cannot be
undone).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin  # the arm's kinematics are Pinocchio's anyway (ArmKinematics); no per-call import
from numpy.typing import NDArray

from vsredund.config.enums import RobotMode
from vsredund.control.context import ImageMargins, Proximity
from vsredund.control.occlusion import occluder_in_view, occlusion_image_margins
from vsredund.errors import ServoStop
from vsredund.plant import Applied, JointInfo, LinkMesh, Measurement, PlantInfo, PlantReport, saturation_scale
from vsredund.spatial import inverse
from vsredund.vision.features import project_points
from vsredund.vision.source import Features, FeatureSource

if TYPE_CHECKING:
    from vsredund.robot.kinematics import ArmKinematics
    from vsredund.sim.mujoco import MujocoArm
    from vsredund.sim.mujoco.collisions import SceneCollisions
    from vsredund.sim.mujoco.distances import ObstacleDistances
    from vsredund.vision.camera import PinholeCamera


__all__ = ["AnalyticFeatures", "ArmLinks", "ArmPlant"]


class AnalyticFeatures:
    """Ground truth: the target's corners projected with the true pose and true depths."""

    def __init__(self, corners_target: NDArray[np.float64]) -> None:
        self.corners_target = corners_target

    def features(self, q: NDArray[np.float64], T_cam_target: NDArray[np.float64]) -> Features:
        try:
            s, Z = project_points(T_cam_target, self.corners_target)
        except ValueError as exc:
            raise ServoStop(f"target lost ({exc})") from None
        return Features(s=s, Z=Z)

    def report(self) -> dict[str, float]:
        return {}


class ArmLinks:
    """The arm's link meshes (from the MuJoCo model) and their poses T_world_link (from Pinocchio)."""

    def __init__(self, kinematics: ArmKinematics, sim: MujocoArm | None) -> None:
        self.kin = kinematics
        self.sim = sim
        # (names, frame ids, a Pinocchio data of their own) of the links with meshes, resolved by meshes()
        self._frames: tuple[list[str], list[int], Any] | None = None

    def meshes(self) -> list[LinkMesh]:
        """Read from the MuJoCo model (:mod:`vsredund.sim.mujoco.link_meshes`): the plant's simulator when there is
        one, else one built for the purpose and closed. Fixes the links :meth:`poses` reports."""
        from vsredund.sim.mujoco.link_meshes import arm_link_meshes  # imports mujoco: only when meshes are wanted

        meshes = arm_link_meshes(self.sim if self.sim is not None else self.kin.description)
        self._frames = self._resolve(list(dict.fromkeys(mesh.link for mesh in meshes)))
        return meshes

    def poses(self, q: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """T_world_link (4×4) of each link at q, from Pinocchio (the controller's kinematics); a data of its
        own keeps the measurement's untouched. Every URDF link until :meth:`meshes` has been called."""
        frames = self._frames
        if frames is None:
            body = pin.FrameType.BODY
            frames = self._frames = self._resolve([f.name for f in self.kin.model.frames if f.type == body])
        names, ids, data = frames
        pin.framesForwardKinematics(self.kin.model, data, q)
        oMf = data.oMf
        return {name: oMf[i].homogeneous for name, i in zip(names, ids, strict=True)}

    def _resolve(self, names: list[str]) -> tuple[list[str], list[int], Any]:
        model = self.kin.model
        ids = [model.getFrameId(name, pin.FrameType.BODY) for name in names]
        missing = [name for name, i in zip(names, ids, strict=True) if i >= model.nframes]
        if missing:
            raise ValueError(f"{self.kin.description.name}: no Pinocchio link frame for {', '.join(missing)}")
        return names, ids, model.createData()


class ArmPlant:
    def __init__(
        self,
        kinematics: ArmKinematics,
        q_start: NDArray[np.float64],
        T_world_target: NDArray[np.float64],
        source: FeatureSource,
        corners_target: NDArray[np.float64],
        camera: PinholeCamera | None = None,
        mode: RobotMode = RobotMode.KINEMATIC,
        sim: MujocoArm | None = None,
        max_linear_speed: float | None = None,
        max_angular_speed_rad: float | None = None,
        gravity_compensation: bool = True,
        obstacles: ObstacleDistances | None = None,
        occluder: bool = False,
        collisions: SceneCollisions | None = None,
    ) -> None:
        mode = RobotMode(mode)
        if mode is RobotMode.DYNAMIC and sim is None:
            raise ValueError("the dynamic mode needs a MujocoArm (sim)")
        self.gravity_compensation = gravity_compensation
        self.kin = kinematics
        self.n_dof: int = kinematics.n
        self.mode = mode
        self.sim = sim
        self.source = source
        self._frame = 0  # images rendered so far (= the iteration of the next measurement): scene events' clock
        self.T_world_target = np.asarray(T_world_target, dtype=np.float64)
        self.q = np.array(q_start, dtype=np.float64)
        self.q_min, self.q_max, self.qdot_max = kinematics.q_min, kinematics.q_max, kinematics.qdot_max
        self._J_cam = np.zeros((6, self.n_dof))
        self._T_world_cam = np.eye(4)
        self.velocity_saturated_iterations = 0
        self.max_linear_speed = max_linear_speed  # [m/s] on ||v|| of the camera twist, None: unbounded
        self.max_angular_speed_rad = max_angular_speed_rad  # [rad/s] on ||ω||
        self.torque_saturated_iterations = 0
        self.peak_torque_demand_ratio = 0.0
        self.obstacles = obstacles
        self.collisions = collisions
        # the last q found clear (the plant's q arrays are replaced, never written in place)
        self._collision_free_q: NDArray[np.float64] | None = None
        self.time_s = 0.0  # the plant's clock: moving obstacles are placed at it
        self.min_obstacle_distance_m = np.inf
        self.camera = camera
        self.min_occlusion_margin_px = np.inf  # over the measurements with an occluder in view
        self.occluder_seen = False
        # the proximity at (q, time) computed by apply()'s collision check, reused by the next measure()
        self._proximity_cache: tuple[NDArray[np.float64], float, Proximity] | None = None
        self._info = PlantInfo(
            n_dof=self.n_dof,
            corners_target_m=corners_target,
            T_world_target=self.T_world_target,
            camera=camera,
            joints=JointInfo(tuple(kinematics.joint_names), self.q_min, self.q_max, self.qdot_max),
            links=ArmLinks(kinematics, sim),
            occluder=occluder,
        )
        if sim is not None:
            sim.set_q(self.q)

    def measure(self) -> Measurement:
        q = self.sim.q if self.mode is RobotMode.DYNAMIC and self.sim is not None else self.q
        self.q = q
        self._check_collisions(q)  # the start (and, dynamic mode, where physics took the arm)
        T_world_cam, J_cam = self.kin.camera_pose_and_jacobian(q)
        self._J_cam, self._T_world_cam = J_cam, T_world_cam
        T_cam_target = inverse(T_world_cam) @ self.T_world_target
        proximity = self._proximity(q, self.time_s)
        sim = self.sim
        if self.camera is not None and sim is not None:  # rendered: the simulator's scene of this frame
            if self.mode is RobotMode.KINEMATIC:
                sim.set_q(q)  # the integrated q (dynamic mode: MuJoCo's own state already)
            sim.play_scene(self._frame, T_cam_target)  # the scenario's scene events (an occluder entering)
            self._frame += 1
        f = self.source.features(q, T_cam_target)
        occlusion = self._occlusion(f, T_world_cam, J_cam)
        return Measurement(
            s=f.s,
            Z=f.Z,
            T_cam_target=T_cam_target,
            q=q.copy(),
            J_cam=J_cam,
            T_world_cam=T_world_cam,
            image=f.image,
            corners_px=f.corners_px,
            proximity=proximity,
            occlusion=occlusion,
        )

    def _occlusion(
        self, f: Features, T_world_cam: NDArray[np.float64], J_cam: NDArray[np.float64]
    ) -> ImageMargins | None:
        """The occluder's image margins to the measured features [px] and their joint rows, when an occluder
        is in view (its geometry is known; the features are the detector's)."""
        occluder = None if self.sim is None else self.sim.occluder_world
        if occluder is None or self.camera is None:
            return None
        center_world, radius_m, velocity_world = occluder
        T_cam_world = inverse(T_world_cam)
        center_cam = T_cam_world[:3, :3] @ center_world + T_cam_world[:3, 3]
        camera = self.camera
        if not occluder_in_view(center_cam, radius_m, camera.f_px, camera.width_px, camera.height_px):
            return None  # behind or beside the camera, or outside the image: it hides nothing
        velocity_cam = T_cam_world[:3, :3] @ velocity_world
        occlusion = occlusion_image_margins(f.s, f.Z, center_cam, radius_m, camera.f_px, J_cam, velocity_cam)
        self.occluder_seen = True
        self.min_occlusion_margin_px = min(self.min_occlusion_margin_px, float(occlusion.margin_px.min()))
        return occlusion

    def info(self) -> PlantInfo:
        return self._info

    def apply(self, qdot: NDArray[np.float64], dt_s: float) -> Applied:
        # Joint-velocity limits: one factor for the whole vector keeps the direction of the command.
        ratio = np.abs(qdot) / self.qdot_max
        worst = float(ratio.max())
        scale = 1.0 / worst if worst > 1.0 else 1.0
        if scale < 1.0:
            self.velocity_saturated_iterations += 1
        # The camera-twist bounds, on J_cam q̇ as measured at this iteration (the free camera's rule).
        scale = min(scale, saturation_scale(self._J_cam @ qdot, self.max_linear_speed, self.max_angular_speed_rad))
        if scale < 1.0:
            qdot = qdot * scale
        q_next = self.q + qdot * dt_s
        self._check_limits(q_next)
        if self.mode is RobotMode.DYNAMIC and self.sim is not None:
            gravity = self.kin.gravity_torque if self.gravity_compensation else None
            result = self.sim.step_dynamic(qdot, dt_s, feedforward_Nm=gravity)
            self.torque_saturated_iterations += int(result.torque_saturated.any())
            self.peak_torque_demand_ratio = max(self.peak_torque_demand_ratio, result.peak_torque_demand_ratio)
            self._check_limits(result.q)
            self._check_collisions(result.q)
            self._proximity(result.q, self.time_s + dt_s)  # after the fact: physics cannot be undone
            # What the arm did over the period (module docstring), not the servo's state at its end.
            qdot_applied = (result.q - self.q) / dt_s
            T_cam_k_cam_k1 = inverse(self._T_world_cam) @ self.kin.camera_pose(result.q)
            twist_cam = pin.log6(pin.SE3(T_cam_k_cam_k1)).vector / dt_s
            self.q = result.q
            self.time_s += dt_s
            return Applied(twist_cam=twist_cam, qdot=qdot_applied, scale=scale)
        self._proximity(q_next, self.time_s + dt_s, applying=True)
        self._check_collisions(q_next, applying=True)
        self.q = q_next
        self.time_s += dt_s
        return Applied(twist_cam=self._J_cam @ qdot, qdot=qdot, scale=scale)

    def halt(self) -> None:
        """Zero joint velocity to the low-level controller, as a safe stop must (the servos then brake)."""
        if self.sim is not None:
            self.sim.command_velocity(np.zeros(self.n_dof))

    def report(self) -> PlantReport:
        """Plant-specific metrics and events at the end of a run (MuJoCo warnings in dynamic mode, the
        feature source's own metrics, e.g. the detection error of rendered features)."""
        events = []
        if self.sim is not None:
            warnings = self.sim.warning_counts()
            if warnings:
                events.append("MuJoCo warnings: " + ", ".join(f"{k} x{v}" for k, v in sorted(warnings.items())))
        metrics: dict[str, float | int] = {"velocity_saturated_iterations": self.velocity_saturated_iterations}
        if self.mode is RobotMode.DYNAMIC:
            metrics["torque_saturated_iterations"] = self.torque_saturated_iterations
            metrics["peak_torque_demand_ratio"] = self.peak_torque_demand_ratio
        if self.obstacles is not None:
            # smallest robot–obstacle distance measured over the run [m], saturated at the query's distmax
            metrics["min_obstacle_distance"] = float(min(self.min_obstacle_distance_m, self.obstacles.distmax_m))
        if self.occluder_seen:
            # smallest margin of the occluder's image to a detected feature over the run [px]
            metrics["min_occlusion_margin_px"] = float(self.min_occlusion_margin_px)
        metrics.update(self.source.report())
        return PlantReport(metrics=metrics, events=tuple(events))

    def _proximity(self, q: NDArray[np.float64], time_s: float, *, applying: bool = False) -> Proximity | None:
        """Robot–obstacle distances at (q, time_s) with their Jacobians ḋ = a·q̇ + drift, or None without
        obstacles; raises ServoStop when a robot geom touches an obstacle (``applying``: the command that
        would lead there is not applied)."""
        if self.obstacles is None:
            return None
        cache = self._proximity_cache
        if cache is not None and cache[1] == time_s and np.array_equal(cache[0], q):
            proximity = cache[2]
        else:
            proximity = self._measure_proximity(self.obstacles, q, time_s)
            self._proximity_cache = (q.copy(), time_s, proximity)
        if proximity.distance_m.size:
            i = int(np.argmin(proximity.distance_m))
            d_min = float(proximity.distance_m[i])
            if not applying:  # a refused command's state is never reached: it is not a measured distance
                self.min_obstacle_distance_m = min(self.min_obstacle_distance_m, d_min)
            if d_min <= 0.0:
                what = "; command not applied" if applying else ""
                raise ServoStop(f"collision: {proximity.labels[i]} touch (distance {d_min:.4f} m <= 0){what}")
        return proximity

    def _measure_proximity(self, obstacles: ObstacleDistances, q: NDArray[np.float64], time_s: float) -> Proximity:
        pairs = obstacles.query(q, time_s)
        offset = pairs.point_robot_world - pairs.point_obstacle_world
        length = np.linalg.norm(offset, axis=1)
        # unit normal from the obstacle to the robot; zero where the two points coincide (touching)
        normal = np.divide(offset, length[:, None], out=np.zeros_like(offset), where=length[:, None] > 0.0)
        J = self.kin.point_jacobians(q, pairs.links, pairs.point_robot_world)
        return Proximity(
            distance_m=pairs.distance_m,
            distance_jacobian=np.einsum("ik,ikn->in", normal, J),
            drift_m_s=-np.einsum("ik,ik->i", normal, pairs.velocity_obstacle_world),
            labels=tuple(f"link {link} and obstacle #{k}" for link, k in zip(pairs.links, pairs.obstacle, strict=True)),
        )

    def _check_collisions(self, q: NDArray[np.float64], *, applying: bool = False) -> None:
        """ServoStop when the arm at q is below the floor, in the target board or in itself (``applying``: the
        command that would lead there is not applied)."""
        if self.collisions is None:
            return
        if q is self._collision_free_q:  # the q that apply() checked and made the plant's: never queried twice
            return
        contact = self.collisions.first_contact(q)
        if contact is not None:
            what = "; command not applied" if applying else ""
            raise ServoStop(f"collision: {contact}{what}")
        self._collision_free_q = q

    def _check_limits(self, q: NDArray[np.float64]) -> None:
        below = q < self.q_min
        above = q > self.q_max
        if below.any() or above.any():
            i = int(np.argmax(below | above))
            side, limit = ("lower", self.q_min[i]) if below[i] else ("upper", self.q_max[i])
            raise ServoStop(
                f"joint limit: {self.kin.joint_names[i]} would cross its {side} limit "
                f"({q[i]:.4f} rad vs {limit:.4f} rad); command not applied"
            )
