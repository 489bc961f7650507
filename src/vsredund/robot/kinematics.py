"""ArmKinematics: the kinematic truth of one arm with its wrist camera, from the URDF through Pinocchio.

The camera is an operational frame of the Pinocchio model, placed at ``T_flange_cam`` (robot.toml) on
the flange, so its pose and Jacobian come straight from Pinocchio. Camera frame = VISION convention,
used everywhere in vsredund: x right, y down, z forward along the optical axis. Twists are (v, ω).
Frame and joint ids are resolved once in ``__init__``; the per-iteration methods do no name look-ups.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from vsredund.errors import ModelError
from vsredund.robot.description import RobotDescription, load_description
from vsredund.robot.ik import solve_ik

CAMERA_FRAME = "camera"


class ArmKinematics:
    """Forward kinematics, camera Jacobian and IK of an arm whose locked joints are removed (n dof)."""

    def __init__(self, description: RobotDescription | str) -> None:
        desc = load_description(description) if isinstance(description, str) else description
        self.description = desc
        try:
            full = pin.buildModelFromUrdf(str(desc.urdf_path))
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"Pinocchio cannot load {desc.urdf_path}: {exc}") from exc

        q_ref = pin.neutral(full)
        lock_ids = []
        for joint, value in desc.locked_joints:
            if not full.existJointName(joint):
                raise ModelError(
                    f"{desc.source}: key 'locked_joints.{joint}': no such joint in {desc.urdf_path.name}; "
                    f"joints: {', '.join(list(full.names)[1:])}"
                )
            jid = full.getJointId(joint)
            q_ref[full.joints[jid].idx_q] = value
            lock_ids.append(jid)
        model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full
        if model.nq != model.nv:
            raise ModelError(f"{desc.urdf_path.name}: only revolute/prismatic joints are supported (nq ≠ nv)")

        if not model.existFrame(desc.flange_frame):
            raise ModelError(
                f"{desc.source}: key 'flange_frame': no frame {desc.flange_frame!r} in "
                f"{desc.urdf_path.name}; "
                f"frames: {', '.join(f.name for f in model.frames)}"
            )
        self.flange_frame_id: int = model.getFrameId(desc.flange_frame)
        flange = model.frames[self.flange_frame_id]
        # The camera sits on the flange's parent joint, at the flange placement composed with the mount.
        camera = pin.Frame(
            CAMERA_FRAME,
            flange.parentJoint,
            self.flange_frame_id,
            flange.placement * pin.SE3(desc.T_flange_cam),
            pin.FrameType.OP_FRAME,
        )
        self.camera_frame_id: int = model.addFrame(camera)
        self.model = model
        self.data = model.createData()
        self._link_frames: dict[str, int] = {}  # URDF link name -> BODY frame id, resolved on first use

        self.n: int = model.nq
        self.joint_names: tuple[str, ...] = tuple(model.names[1:])
        self.q_min: NDArray[np.float64] = model.lowerPositionLimit.copy()  # [rad]
        self.q_max: NDArray[np.float64] = model.upperPositionLimit.copy()  # [rad]
        self.qdot_max: NDArray[np.float64] = model.velocityLimit.copy()  # [rad/s], from the URDF
        self.tau_max: NDArray[np.float64] = model.effortLimit.copy()  # [N·m], from the URDF
        self._gravity_data = model.createData()  # apart from self.data: the measurement's kinematics stay as they are

        q_home = desc.q_home
        if q_home.shape != (self.n,):
            raise ModelError(f"{desc.source}: key 'home.q_rad': expected {self.n} joint values, got {q_home.size}")
        if np.any(q_home < self.q_min) or np.any(q_home > self.q_max):
            raise ModelError(
                f"{desc.source}: key 'home.q_rad': outside the joint limits "
                f"[{np.round(self.q_min, 4)}, {np.round(self.q_max, 4)}]"
            )
        self.q_home: NDArray[np.float64] = q_home.copy()

    def camera_pose(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """T_world_cam (4×4) at joint positions q [rad]."""
        return self.camera_placement(q).homogeneous

    def camera_placement(self, q: NDArray[np.float64]) -> pin.SE3:
        """The camera pose as a Pinocchio SE3 (a copy), for callers that compose with Pinocchio."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.SE3(pin.updateFramePlacement(self.model, self.data, self.camera_frame_id))

    def camera_jacobian(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """6×n Jacobian mapping q̇ to the camera twist (v, ω) expressed in the camera frame (pin.LOCAL)."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.camera_frame_id, pin.LOCAL)

    def camera_pose_and_jacobian(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Both of the above from one kinematics pass: (T_world_cam, J_cam) — the servo loop's call."""
        pin.computeJointJacobians(self.model, self.data, q)  # also runs forward kinematics
        T_world_cam = pin.updateFramePlacement(self.model, self.data, self.camera_frame_id).homogeneous
        J_cam = pin.getFrameJacobian(self.model, self.data, self.camera_frame_id, pin.LOCAL)
        return T_world_cam, J_cam

    def gravity_torque(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """g(q) [N·m]: the joint torques that hold the arm still at q against gravity (Pinocchio's RNEA at
        q̇ = q̈ = 0, the model-based gravity compensation of a real arm's controller)."""
        return pin.computeGeneralizedGravity(self.model, self._gravity_data, q).copy()

    def flange_pose(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """T_world_flange (4×4): the frame the camera is mounted on."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.flange_frame_id).homogeneous

    def within_limits(self, q: NDArray[np.float64]) -> bool:
        return bool(np.all(q >= self.q_min) and np.all(q <= self.q_max))

    def random_configuration(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """Uniform in the joint-limit box: for tests and IK restarts."""
        return rng.uniform(self.q_min, self.q_max)

    def solve_ik(
        self,
        T_world_cam_goal: NDArray[np.float64],
        q_seed: NDArray[np.float64] | None = None,
        **options: Any,
    ) -> NDArray[np.float64]:
        """q within the joint limits with camera_pose(q) = T_world_cam_goal, from q_seed (default: home).

        Options and algorithm: :func:`vsredund.robot.ik.solve_ik`. Raises
        :class:`vsredund.errors.UnreachableError` when no such q is found.
        """
        return solve_ik(self, T_world_cam_goal, self.q_home if q_seed is None else q_seed, **options)

    def point_jacobians(
        self, q: NDArray[np.float64], links: Sequence[str], points_world: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """m×3×n Jacobians of points fixed to links (URDF names) at ``points_world`` [m]: ṗ = J q̇ (world).

        From each link frame's LOCAL_WORLD_ALIGNED Jacobian (v_o, ω): ṗ = v_o + ω × (p − o)."""
        pin.computeJointJacobians(self.model, self.data, q)  # also runs forward kinematics
        out = np.zeros((len(links), 3, self.n))
        for i, link in enumerate(links):
            fid = self._link_frame(link)
            o = pin.updateFramePlacement(self.model, self.data, fid).translation
            J = pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
            r = np.asarray(points_world[i]) - o
            out[i] = J[:3] - _skew(r) @ J[3:]
        return out

    def _link_frame(self, link: str) -> int:
        fid = self._link_frames.get(link)
        if fid is None:
            fid = self.model.getFrameId(link, pin.FrameType.BODY)
            if fid >= self.model.nframes:
                raise ModelError(f"{self.description.name}: no link {link!r} in the Pinocchio model")
            self._link_frames[link] = fid
        return fid


def _skew(r: NDArray[np.float64]) -> NDArray[np.float64]:
    """[r]× such that [r]× w = r × w."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
