"""Plain arrays and config values in, the compiled free-camera run out, as a :class:`Trajectory` equal to the
one :class:`vsredund.servo.ServoLoop` gives (same columns, outcome, stop reason and events).

Without numba the same call runs the numpy reference (ServoLoop on a FreeCamera) after a one-line notice on
stderr, so `--engine compiled` never fails for want of a compiler.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsredund.config import ControllerConfig, GainSchedule, Law, Projector, Switch
from vsredund.kernel import codes, loop
from vsredund.kernel.jit import NUMBA_AVAILABLE, warn_fallback
from vsredund.trajectory import CONTROL_SCALARS, Trajectory, column_names
from vsredund.vision.features import DepthMode

if TYPE_CHECKING:
    from vsredund.config import Scenario

_LAW = {Law.CLASSIC: codes.LAW_CLASSIC, Law.NORM: codes.LAW_NORM, Law.BLEND: codes.LAW_BLEND}
_PROJECTOR = {
    Projector.CLASSIC: codes.PROJ_CLASSIC,
    Projector.NORM: codes.PROJ_NORM,
    Projector.SWITCHED: codes.PROJ_SWITCHED,
}
_SCHEDULE = {
    GainSchedule.CONSTANT: codes.GAIN_CONSTANT,
    GainSchedule.ERROR_NORM: codes.GAIN_ERROR_NORM,
    GainSchedule.BETA: codes.GAIN_BETA,
}
_DEPTH = {
    DepthMode.CURRENT: codes.DEPTH_CURRENT,
    DepthMode.DESIRED: codes.DEPTH_DESIRED,
    DepthMode.MEAN: codes.DEPTH_MEAN,
}


@dataclass(frozen=True)
class FreeCameraRun:
    """The free-camera problem as plain values: what both engines need, nothing of the scenario file."""

    T_cam_target: NDArray[np.float64]  # 4×4 start pose of the target in the camera frame
    corners_target: NDArray[np.float64]  # N×3 target points in the target frame (m)
    s_star: NDArray[np.float64]  # 2N desired features
    Z_star: NDArray[np.float64]  # N desired depths (m)
    law: Law = Law.CLASSIC
    projector: Projector = Projector.SWITCHED
    gain_schedule: GainSchedule = GainSchedule.CONSTANT
    gain: float = 0.5  # λ or λ0 [1/s]
    e0: float = 0.1
    e1: float = 0.3
    depth_mode: DepthMode = DepthMode.CURRENT
    g: NDArray[np.float64] | None = None  # constant secondary twist (m/s, rad/s), None: no secondary task
    max_linear_speed: float | None = None  # m/s
    max_angular_speed_rad: float | None = None  # rad/s
    dt_s: float = 0.04
    max_iterations: int = 1500
    tolerance: float = 1e-4
    divergence_factor: float = 50.0


def run_free_camera_compiled(run: FreeCameraRun) -> Trajectory:
    """The free-camera run through the numba kernel (or the numpy reference without numba)."""
    if not NUMBA_AVAILABLE:
        warn_fallback()
        return run_free_camera_numpy(run)
    n_points = run.corners_target.shape[0]
    columns = column_names(2 * n_points, None)
    data = np.zeros((run.max_iterations, len(columns)))
    Z_last = np.zeros(n_points)
    has_g = run.g is not None
    rows, outcome, fallback_count, fallback_first = loop.free_camera_loop(
        np.ascontiguousarray(run.T_cam_target),
        np.ascontiguousarray(run.corners_target),
        run.s_star,
        run.Z_star,
        _DEPTH[run.depth_mode],
        _LAW[run.law],
        _PROJECTOR[run.projector],
        _SCHEDULE[run.gain_schedule],
        float(run.gain),
        float(run.e0),
        float(run.e1),
        run.g if run.g is not None else np.zeros(6),
        has_g,
        -1.0 if run.max_linear_speed is None else float(run.max_linear_speed),
        -1.0 if run.max_angular_speed_rad is None else float(run.max_angular_speed_rad),
        float(run.dt_s),
        int(run.max_iterations),
        float(run.tolerance),
        float(run.divergence_factor),
        data,
        Z_last,
    )
    stop_reason = None
    if outcome == codes.TARGET_LOST:
        # the message of sim/free_camera.FreeCamera.measure and vision/features.project_points
        stop_reason = (
            f"target lost (target point behind or on the camera plane (depths {Z_last} m)) at iteration {rows}"
        )
    elif outcome == codes.NON_FINITE:
        stop_reason = f"non-finite command at iteration {rows - 1}"
    elif outcome == codes.DIVERGED:
        stop_reason = f"diverged at iteration {rows - 1} (‖e‖ = {data[rows - 1, 2]:.3g})"
    events = []
    if fallback_count:  # the wording of servo.ServoLoop.run
        events.append(
            f"norm operator singular (e = 0 or e in Ker(J^T)) at {fallback_count} iteration(s), "
            f"first at {fallback_first}: classical law/projector used there"
        )
    if stop_reason is not None:
        events.append(f"stopped: {stop_reason}")
    return Trajectory(
        columns=columns,
        data=data[:rows].copy(),
        dt_s=run.dt_s,
        s_star=run.s_star,
        has_secondary=has_g,
        converged=outcome == codes.CONVERGED,
        stop_reason=stop_reason,
        events=events,
    )


def load_compiled() -> None:
    """Load the free-camera kernel's machine code now (from numba's cache, or compile it once), by a
    one-iteration run of a square seen head-on: a sweep worker does it while the plan is being made, so its
    first real run does not wait for it."""
    from vsredund.vision.features import project_points, square_corners

    corners = square_corners(0.1)
    T_cam_target = np.eye(4)
    T_cam_target[2, 3] = 0.5
    s_star, Z_star = project_points(T_cam_target, corners)
    run_free_camera_compiled(FreeCameraRun(T_cam_target, corners, s_star, Z_star, max_iterations=1))


def run_free_camera_numpy(run: FreeCameraRun) -> Trajectory:
    """The same run through the numpy reference: ServoLoop on a FreeCamera."""
    from vsredund.control.controller import RedundancyController
    from vsredund.control.secondary import ConstantTwist
    from vsredund.servo import ServoLoop
    from vsredund.sim.free_camera import FreeCamera
    from vsredund.vision.tasks import PointFeatureTask

    config = ControllerConfig(
        law=run.law, projector=run.projector, gain=run.gain, gain_schedule=run.gain_schedule, e0=run.e0, e1=run.e1
    )
    tasks = [] if run.g is None else [ConstantTwist(run.g)]
    plant = FreeCamera(run.T_cam_target, run.corners_target, run.max_linear_speed, run.max_angular_speed_rad)
    return ServoLoop(
        plant=plant,
        controller=RedundancyController(config, tasks),
        task=PointFeatureTask(run.s_star, run.Z_star, run.depth_mode),
        dt_s=run.dt_s,
        max_iterations=run.max_iterations,
        tolerance=run.tolerance,
        divergence_factor=run.divergence_factor,
    ).run()


def compiled_control_law(
    e: ArrayLike,
    J: ArrayLike,
    g: ArrayLike | None,
    law: Law | str = Law.CLASSIC,
    projector: Projector | str = Projector.SWITCHED,
    gain_schedule: GainSchedule | str = GainSchedule.CONSTANT,
    gain: float = 0.5,
    e0: float = 0.1,
    e1: float = 0.3,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], dict[str, float]]:
    """The compiled redundancy law for an arm: (q̇, q̇_main, P·g, scalars) for e (k), J (k×n), g (n or None).

    ``scalars``: error_norm, switch_weight, law_weight, projector_weight, gain, fallback, pg_norm_ratio,
    pg_along_g, g_norm (the logged quantities of :class:`vsredund.control.ControlStep`). For
    secondary tasks that do not read P (constant twist or joint velocity, gradient joint-limit avoidance).
    Needs numba.
    """
    e_arr = np.ascontiguousarray(e, dtype=np.float64)
    J_arr = np.ascontiguousarray(J, dtype=np.float64)
    if e_arr.ndim != 1 or J_arr.ndim != 2 or J_arr.shape[0] != e_arr.shape[0]:
        raise ValueError(f"e must be a k-vector and J a k×n matrix, got shapes {e_arr.shape} and {J_arr.shape}")
    k, n = J_arr.shape
    g_arr = np.zeros(n) if g is None else np.ascontiguousarray(g, dtype=np.float64)
    if g_arr.shape != (n,):
        raise ValueError(f"g must have {n} components (one per joint), got shape {g_arr.shape}")
    qdot_main, qdot_sec, scalars = np.empty(n), np.empty(n), np.empty(9)
    loop.control_law(
        e_arr,
        J_arr,
        g_arr,
        g is not None,
        _LAW[Law(law)],
        _PROJECTOR[Projector(projector)],
        _SCHEDULE[GainSchedule(gain_schedule)],
        float(gain),
        float(e0),
        float(e1),
        np.empty((k, n)),
        np.empty((n, n)),
        qdot_main,
        qdot_sec,
        scalars,
    )
    return qdot_main + qdot_sec, qdot_main, qdot_sec, dict(zip(CONTROL_SCALARS, scalars.tolist(), strict=True))


def unsupported(scenario: Scenario) -> str | None:
    """Why the compiled kernel cannot run `scenario` (None: it can): what the kernel does not implement."""
    ctrl = scenario.controller
    if scenario.plant.is_arm:
        return f"it runs free-camera scenarios, not {scenario.plant.value!r}"
    if ctrl.switch is not Switch.PAPER:
        return f"[controller] switch = {ctrl.switch.value!r} is not compiled"
    if ctrl.custom is not None or ctrl.feature_task is not None or scenario.secondary.tasks:
        return "plug-ins (your own controller, feature task or secondary tasks) run on the numpy reference"
    return None


def free_camera_run(scenario: Scenario) -> FreeCameraRun:
    """The scenario's free-camera problem as plain values (the one place that reads the Scenario object)."""
    from vsredund.build import depth_mode
    from vsredund.spatial import pose_from_vector
    from vsredund.vision.features import project_points, square_corners

    reason = unsupported(scenario)
    if reason is not None:
        raise ValueError(f"{scenario.label}: the compiled kernel cannot run this scenario: {reason}")
    corners = square_corners(scenario.target.side_m)
    s_star, Z_star = project_points(pose_from_vector(np.array(scenario.camera.goal)), corners)
    twist = scenario.secondary.twist_cam
    cfg = scenario.controller
    return FreeCameraRun(
        T_cam_target=pose_from_vector(np.array(scenario.camera.start)),
        corners_target=corners,
        s_star=s_star,
        Z_star=Z_star,
        law=cfg.law,
        projector=cfg.projector,
        gain_schedule=cfg.gain_schedule,
        gain=cfg.gain,
        e0=cfg.e0,
        e1=cfg.e1,
        depth_mode=depth_mode(scenario),
        g=None if twist is None else np.array(twist),
        max_linear_speed=scenario.max_linear_speed,
        max_angular_speed_rad=scenario.max_angular_speed_rad,
        dt_s=scenario.dt_s,
        max_iterations=scenario.max_iterations,
        tolerance=scenario.tolerance,
    )
