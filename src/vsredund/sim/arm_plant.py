"""An arm with a wrist camera as a servo plant, at joint-velocity level.

Kinematics (camera pose, J_cam) always come from Pinocchio (:class:`vsredund.robot.ArmKinematics`);
the plant integrates q in one of two modes:

- ``kinematic``: q ← q + q̇·dt, exact for a joint velocity held over the period; no physics.
- ``dynamic``: MuJoCo physics (:class:`vsredund.sim.mujoco.MujocoArm`) with gravity compensation and
  joint-velocity servos tracking q̇ over the period, as a robot's low-level velocity controller would.

Where the features come from is a separate :class:`FeatureSource` (analytic projection here, rendered
images + corner detection in :mod:`vsredund.vision`), so the measurement step can be swapped.

Safety, enforced here and recorded: the joint-velocity limits of the URDF are met by scaling the whole
q̇ (its direction kept); a command that would take a joint past a position limit within the period is
never applied — the run stops with the joint's name and limit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin  # the arm's kinematics are Pinocchio's anyway (ArmKinematics); no per-call import
from numpy.typing import NDArray

from vsredund.errors import ServoStop
from vsredund.plant import Applied, Measurement
from vsredund.spatial import inverse
from vsredund.vision.features import project_points
from vsredund.vision.source import Features, FeatureSource

if TYPE_CHECKING:
    from vsredund.robot.kinematics import ArmKinematics
    from vsredund.sim.mujoco import MujocoArm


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


class ArmPlant:
    def __init__(
        self,
        kinematics: ArmKinematics,
        q_start: NDArray[np.float64],
        T_world_target: NDArray[np.float64],
        source: FeatureSource,
        mode: str = "kinematic",
        sim: MujocoArm | None = None,
    ) -> None:
        if mode not in ("kinematic", "dynamic"):
            raise ValueError(f"mode must be 'kinematic' or 'dynamic', got {mode!r}")
        if mode == "dynamic" and sim is None:
            raise ValueError("the dynamic mode needs a MujocoArm (sim)")
        self.kin = kinematics
        self.n_dof: int = kinematics.n
        self.mode = mode
        self.sim = sim
        self.source = source
        self.T_world_target = np.asarray(T_world_target, dtype=np.float64)
        self.q = np.array(q_start, dtype=np.float64)
        self.q_min, self.q_max, self.qdot_max = kinematics.q_min, kinematics.q_max, kinematics.qdot_max
        self._J_cam = np.zeros((6, self.n_dof))
        self.T_world_cam = np.eye(4)
        self.velocity_saturated_iterations = 0
        # (names, frame ids, a Pinocchio data of their own) for link_poses, resolved on first use
        self._link_frames: tuple[list[str], list[int], Any] | None = None
        if sim is not None:
            sim.set_q(self.q)

    def measure(self) -> Measurement:
        q = self.sim.q if self.mode == "dynamic" and self.sim is not None else self.q
        self.q = q
        T_world_cam, J_cam = self.kin.camera_pose_and_jacobian(q)
        self.T_world_cam = T_world_cam
        self._J_cam = J_cam
        f = self.source.features(q, inverse(T_world_cam) @ self.T_world_target)
        return Measurement(s=f.s, Z=f.Z, q=q.copy(), J_cam=J_cam, image=f.image, corners_px=f.corners_px)

    def apply(self, qdot: NDArray[np.float64], dt_s: float) -> Applied:
        # Joint-velocity limits: one factor for the whole vector keeps the direction of the command.
        ratio = np.abs(qdot) / self.qdot_max
        worst = float(ratio.max())
        scale = 1.0 / worst if worst > 1.0 else 1.0
        if scale < 1.0:
            self.velocity_saturated_iterations += 1
            qdot = qdot * scale
        q_next = self.q + qdot * dt_s
        self._check_limits(q_next)
        if self.mode == "dynamic" and self.sim is not None:
            result = self.sim.step_dynamic(qdot, dt_s)
            self._check_limits(result.q)
            qdot_applied = result.qdot
            self.q = result.q
        else:
            qdot_applied = qdot
            self.q = q_next
        return Applied(twist_cam=self._J_cam @ qdot_applied, qdot=qdot_applied, scale=scale)

    def halt(self) -> None:
        """Zero joint velocity to the low-level controller, as a safe stop must (the servos then brake)."""
        if self.sim is not None:
            self.sim.command_velocity(np.zeros(self.n_dof))

    def report(self) -> tuple[dict[str, object], list[str]]:
        """Plant-specific metrics and events at the end of a run (MuJoCo warnings in dynamic mode)."""
        events = []
        if self.sim is not None:
            warnings = self.sim.warning_counts()
            if warnings:
                events.append("MuJoCo warnings: " + ", ".join(f"{k} x{v}" for k, v in sorted(warnings.items())))
        extras: dict[str, object] = {"velocity_saturated_iterations": self.velocity_saturated_iterations}
        source_report = getattr(self.source, "report", None)  # e.g. the detection error of rendered features
        if source_report is not None:
            extras.update(source_report())
        return extras, events

    def link_meshes(self) -> list[tuple[str, NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], object]]:
        """The links' triangle meshes for 3-D views: ``(link, vertices V×3 m, faces F×3, T_link_mesh, rgb)``.

        Read from the MuJoCo model (:mod:`vsredund.sim.mujoco.link_meshes`): ``self.sim`` when present, else one
        built for the purpose and closed. Also fixes the links :meth:`link_poses` reports (those with meshes).
        """
        from vsredund.sim.mujoco.link_meshes import arm_link_meshes  # imports mujoco: only when meshes are wanted

        meshes = arm_link_meshes(self.sim if self.sim is not None else self.kin.description)
        self._link_frames = self._resolve_link_frames(dict.fromkeys(mesh.link for mesh in meshes))
        return [tuple(mesh) for mesh in meshes]  # type: ignore[misc]

    def link_poses(self, q: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """T_world_link (4×4) of each link at joint positions q, from Pinocchio (the controller's kinematics).

        The links are those of :meth:`link_meshes` once it has been called, else every URDF link; frame ids
        are resolved once, and a data of its own keeps the measurement's Pinocchio data untouched.
        """
        frames = self._link_frames
        if frames is None:
            model = self.kin.model
            body = pin.FrameType.BODY
            frames = self._link_frames = self._resolve_link_frames([f.name for f in model.frames if f.type == body])
        names, ids, data = frames
        pin.framesForwardKinematics(self.kin.model, data, q)
        oMf = data.oMf
        return {name: oMf[i].homogeneous for name, i in zip(names, ids, strict=True)}

    def _resolve_link_frames(self, links: object) -> tuple[list[str], list[int], Any]:
        model = self.kin.model
        names = [str(name) for name in links]  # type: ignore[attr-defined]
        ids = [model.getFrameId(name, pin.FrameType.BODY) for name in names]
        missing = [name for name, i in zip(names, ids, strict=True) if i >= model.nframes]
        if missing:
            raise ValueError(f"{self.kin.description.name}: no Pinocchio link frame for {', '.join(missing)}")
        return names, ids, model.createData()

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
