"""Damped-least-squares inverse kinematics of the camera frame, for placing an arm at a scenario's start.

Not used inside the servo loop (the servo laws are the paper's); only to turn a start camera pose into
joint positions. Newton steps on the SE(3) log error, as Pinocchio's documented CLIK example, damped so
that singular configurations do not blow up, clipped to the joint limits at every step, with a few
seeded random restarts because clipping can stall a descent against a limit.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from vsredund.errors import UnreachableError
from vsredund.robot.description import RobotDescription


class IKArm(Protocol):
    """What the solver reads of an arm (:class:`vsredund.robot.kinematics.ArmKinematics` is one), so that the
    kinematics can offer ``solve_ik`` without the two modules importing each other."""

    model: Any  # pin.Model of the n-dof arm with its camera frame
    data: Any  # its pin.Data (the solver's scratch space)
    camera_frame_id: int
    q_min: NDArray[np.float64]  # [rad]
    q_max: NDArray[np.float64]  # [rad]
    description: RobotDescription

    def random_configuration(self, rng: np.random.Generator) -> NDArray[np.float64]: ...


def solve_ik(
    kin: IKArm,
    T_world_cam_goal: NDArray[np.float64],
    q_seed: NDArray[np.float64],
    *,
    position_tol_m: float = 1e-9,
    rotation_tol_rad: float = 1e-9,
    damping: float = 1e-3,
    max_step_rad: float = 0.5,
    max_iterations: int = 200,
    restarts: int = 8,
    seed: int = 0,
) -> NDArray[np.float64]:
    """q in [q_min, q_max] whose camera pose matches the goal within the tolerances.

    ``damping`` is λ in q̇ = Jᵀ(JJᵀ + λ²I)⁻¹e; ``max_step_rad`` caps each Newton step (far from the goal the
    linearisation is poor). The seed is tried first, then ``restarts`` uniform random configurations
    (deterministic ``seed``). Raises UnreachableError with the best residual when none converges.
    """
    model, data, fid = kin.model, kin.data, kin.camera_frame_id
    goal = pin.SE3(np.asarray(T_world_cam_goal, dtype=np.float64))
    rng = np.random.default_rng(seed)
    eye6 = np.eye(6)
    best_q, best_pos, best_rot = np.asarray(q_seed, dtype=np.float64), np.inf, np.inf

    for attempt in range(restarts + 1):
        q = np.clip(q_seed if attempt == 0 else kin.random_configuration(rng), kin.q_min, kin.q_max)
        for _ in range(max_iterations):
            pin.computeJointJacobians(model, data, q)
            cam_M_goal = pin.updateFramePlacement(model, data, fid).actInv(goal)
            err = pin.log6(cam_M_goal).vector  # body twist (v, ω) taking the camera to the goal in 1 s
            pos, rot = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
            if pos + rot < best_pos + best_rot:
                best_q, best_pos, best_rot = q.copy(), pos, rot
            if pos <= position_tol_m and rot <= rotation_tol_rad:
                return q
            J = pin.Jlog6(cam_M_goal) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL)
            dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * eye6, err)
            step = float(np.max(np.abs(dq)))
            if step > max_step_rad:
                dq *= max_step_rad / step
            q = np.clip(q + dq, kin.q_min, kin.q_max)

    goal_vec = np.round(np.concatenate([goal.translation, pin.log3(goal.rotation)]), 4)
    raise UnreachableError(
        f"{kin.description.name}: no joint configuration within the joint limits places the camera at "
        f"(t [m], θu [rad]) = {goal_vec}: best residual {best_pos:.3g} m / {best_rot:.3g} rad after "
        f"{restarts + 1} attempts of {max_iterations} iterations (best q = {np.round(best_q, 4)}). "
        "Move the start pose closer to the robot or check its orientation."
    )
