"""The compiled engine lowers what the one assembly built: :func:`lower` reads a :class:`ServoLoop` (as
:func:`vsredund.build.build_loop` makes it) into plain values, refusing anything the kernel does not
implement, and :func:`run_free_camera_compiled` runs them, giving the :class:`Trajectory` the numpy loop gives
(same columns, outcome, stop reason and events, the stops worded by :mod:`vsredund.servo` itself).

Without numba the same call runs the numpy reference (the ServoLoop of the same values) after a one-line
notice on stderr, so `--engine compiled` never fails for want of a compiler.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsredund.config import ControllerConfig, GainSchedule, Law, Projector, Switch
from vsredund.control.controller import RedundancyController
from vsredund.control.secondary import ConstantTwist
from vsredund.errors import ServoStop
from vsredund.kernel import codes, loop
from vsredund.kernel.jit import NUMBA_AVAILABLE, warn_fallback
from vsredund.servo import ServoLoop
from vsredund.sim.free_camera import FreeCamera
from vsredund.stops import at_iteration, diverged_reason, fallback_event, non_finite_reason, stopped_event
from vsredund.trajectory import CONTROL_SCALARS, Trajectory, column_names
from vsredund.vision.features import DepthMode
from vsredund.vision.tasks import PointFeatureTask, point_names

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
_SWITCH = {Switch.PAPER: codes.SWITCH_PAPER, Switch.VISP: codes.SWITCH_VISP}


@dataclass(frozen=True)
class FreeCameraRun:
    """The free-camera problem as plain values: every setting of the built loop that acts on a free-camera run
    (:func:`lower` reads them, :func:`numpy_loop` builds the loop back from them)."""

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
    switch: Switch = Switch.PAPER
    depth_mode: DepthMode = DepthMode.CURRENT
    g: NDArray[np.float64] | None = None  # constant secondary twist (m/s, rad/s), None: no secondary task
    max_linear_speed: float | None = None  # saturation of ‖v‖ [m/s] (plant), None: none
    max_angular_speed_rad: float | None = None  # saturation of ‖ω‖ [rad/s] (plant), None: none
    # runaway guard (ServoLoop): a command beyond these stops the run (inf: no guard)
    max_command_linear_speed_mps: float = math.inf
    max_command_angular_speed_rad_s: float = math.inf
    # ServoLoop tests it on q̇ where the plant has joints (J_cam), never on the free camera: carried so that
    # numpy_loop(run) is the loop build_loop made, not compiled
    max_command_joint_speed_rad_s: float = math.inf
    goal_depths_m: NDArray[np.float64] | None = None  # Z* for the runaway guard's diagnosis (ServoLoop)
    dt_s: float = 0.04
    max_iterations: int = 1500
    tolerance: float = 1e-4
    divergence_factor: float = 50.0


# How each field of ServoLoop reaches the kernel. A field missing here makes lower() refuse every loop, so a
# setting added to the loop cannot be skipped silently by the compiled engine (tests/kernel/test_parity.py).
_COPIED = (
    "dt_s",
    "max_iterations",
    "tolerance",
    "divergence_factor",
    "goal_depths_m",
    "max_command_linear_speed_mps",
    "max_command_angular_speed_rad_s",
    "max_command_joint_speed_rad_s",
)
_LOWERED_PARTS = ("plant", "controller", "task")  # read below, each of a type the kernel implements
_MUST_BE_EMPTY = {  # what the kernel refuses when set, and why
    "observers": "observers watch the numpy loop's iterations",
    "row_sink": "a compiled run is not streamed (its rows are written after the run)",
    "kinematics": "an arm's kinematics: the kernel runs the free camera",
}


def lower(built: ServoLoop) -> FreeCameraRun:
    """The built loop's settings as plain values; ValueError naming what the kernel does not implement."""
    for f in dataclasses.fields(built):
        name = f.name
        if name not in (*_COPIED, *_LOWERED_PARTS, *_MUST_BE_EMPTY):
            raise ValueError(f"ServoLoop.{name} is not lowered to the compiled kernel")
        if name in _MUST_BE_EMPTY and getattr(built, name):
            raise ValueError(f"ServoLoop.{name} is set: {_MUST_BE_EMPTY[name]}")
    plant, controller, task = built.plant, built.controller, built.task
    for part, kind in ((plant, FreeCamera), (controller, RedundancyController), (task, PointFeatureTask)):
        if type(part) is not kind:
            raise ValueError(f"the kernel implements {kind.__name__}, not {type(part).__name__}")
    assert isinstance(plant, FreeCamera) and isinstance(controller, RedundancyController)
    assert isinstance(task, PointFeatureTask)
    twists = [t for t in controller.tasks if type(t) is ConstantTwist]
    if len(twists) != len(controller.tasks) or len(twists) > 1:
        raise ValueError(f"the kernel implements one constant-twist secondary task, not {list(controller.tasks)!r}")
    g = twists[0].twist_cam if twists else None
    cfg = controller.config
    return FreeCameraRun(
        T_cam_target=plant.T_cam_target,
        corners_target=plant.corners_target,
        s_star=task.s_star,
        Z_star=task.Z_star,
        law=cfg.law,
        projector=cfg.projector,
        gain_schedule=cfg.gain_schedule,
        gain=cfg.gain,
        e0=cfg.e0,
        e1=cfg.e1,
        switch=cfg.switch,
        depth_mode=task.depth_mode,
        g=g,
        max_linear_speed=plant.max_linear_speed,
        max_angular_speed_rad=plant.max_angular_speed_rad,
        **{name: getattr(built, name) for name in _COPIED},
    )


def numpy_loop(run: FreeCameraRun) -> ServoLoop:
    """The numpy loop of `run`: every value of `run` where :func:`lower` read it (lower(numpy_loop(run)) is run)."""
    config = ControllerConfig(
        law=run.law,
        projector=run.projector,
        gain=run.gain,
        gain_schedule=run.gain_schedule,
        e0=run.e0,
        e1=run.e1,
        switch=run.switch,
    )
    tasks = [] if run.g is None else [ConstantTwist(run.g)]
    return ServoLoop(
        plant=FreeCamera(run.T_cam_target, run.corners_target, run.max_linear_speed, run.max_angular_speed_rad),
        controller=RedundancyController(config, tasks, check_inputs=False),
        task=PointFeatureTask(run.s_star, run.Z_star, run.depth_mode),
        **{name: getattr(run, name) for name in _COPIED},
    )


def run_free_camera_numpy(run: FreeCameraRun) -> Trajectory:
    """The same run through the numpy reference: ServoLoop on a FreeCamera."""
    return numpy_loop(run).run()


def _bound(speed: float | None) -> float:
    return math.inf if speed is None else float(speed)


def run_free_camera_compiled(run: FreeCameraRun) -> Trajectory:
    """The free-camera run through the numba kernel (or the numpy reference without numba)."""
    if not NUMBA_AVAILABLE:
        warn_fallback()
        return run_free_camera_numpy(run)
    n_points = run.corners_target.shape[0]
    columns = column_names(2 * n_points, None)
    data = np.zeros((run.max_iterations, len(columns)))
    T_last, L_last, qdot_last = np.empty((4, 4)), np.empty((2 * n_points, 6)), np.empty(6)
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
        _SWITCH[run.switch],
        run.g if run.g is not None else np.zeros(6),
        has_g,
        _bound(run.max_linear_speed),
        _bound(run.max_angular_speed_rad),
        # squared as ServoLoop.__post_init__ squares them, compared with ‖v‖², ‖ω‖² as ServoLoop.step does
        float(run.max_command_linear_speed_mps) ** 2,
        float(run.max_command_angular_speed_rad_s) ** 2,
        float(run.dt_s),
        int(run.max_iterations),
        float(run.tolerance),
        float(run.divergence_factor),
        data,
        T_last,
        L_last,
        qdot_last,
    )
    last_row = dict(zip(columns, data[max(rows - 1, 0)].tolist(), strict=True))  # zeros when no row was written
    stop_reason = _stop_reason(run, outcome, rows, last_row, T_last, L_last, qdot_last)
    events = [] if not fallback_count else [fallback_event(fallback_count, fallback_first)]
    if stop_reason is not None:
        events.append(stopped_event(stop_reason))
    return Trajectory(
        columns=columns,
        data=data[:rows].copy(),
        dt_s=run.dt_s,
        s_star=run.s_star,
        feature_names=point_names(run.corners_target.shape[0]),
        image_points=True,
        has_secondary=has_g,
        converged=outcome == codes.CONVERGED,
        stop_reason=stop_reason,
        events=events,
    )


def _stop_reason(
    run: FreeCameraRun,
    outcome: int,
    rows: int,
    last_row: dict[str, float],
    T_last: NDArray[np.float64],
    L_last: NDArray[np.float64],
    qdot_last: NDArray[np.float64],
) -> str | None:
    """The kernel's stop in the numpy loop's words: its plant, its guard and servo.py's messages."""
    if outcome in (codes.CONVERGED, codes.RAN_OUT):
        return None
    plant = FreeCamera(T_last, run.corners_target)
    if outcome == codes.TARGET_LOST:  # no row for iteration `rows`: the measurement itself failed
        try:
            plant.measure()
        except ServoStop as stop:
            return at_iteration(stop.reason, rows)
        raise AssertionError(f"the kernel lost the target at iteration {rows}, the free camera does not")
    k = rows - 1
    if outcome == codes.NON_FINITE:
        return non_finite_reason(k)
    if outcome == codes.DIVERGED:
        return diverged_reason(k, last_row["error_norm"])
    Z = plant.measure().Z  # the depths of iteration k, as the numpy loop measured them
    return numpy_loop(run).runaway_reason(k, qdot_last, qdot_last, last_row["gain"], Z, L_last)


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
    switch: Switch | str = Switch.PAPER,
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
        _SWITCH[Switch(switch)],
        np.empty((k, n)),
        np.empty((n, n)),
        qdot_main,
        qdot_sec,
        scalars,
    )
    return qdot_main + qdot_sec, qdot_main, qdot_sec, dict(zip(CONTROL_SCALARS, scalars.tolist(), strict=True))


def unsupported(scenario: Scenario) -> str | None:
    """Why the compiled kernel cannot run `scenario` (None: it can), from the scenario alone: what it does not
    implement. Every key of the schema is either honoured by :func:`lower` or refused here
    (tests/kernel/test_compiled_schema_coverage.py)."""
    ctrl = scenario.controller
    if scenario.plant.is_arm:
        return f"it runs free-camera scenarios, not {scenario.plant.value!r}"
    if ctrl.custom is not None or ctrl.feature_task is not None or scenario.secondary.tasks:
        return "plug-ins (your own controller, feature task or secondary tasks) run on the numpy reference"
    return None


def free_camera_run(scenario: Scenario) -> FreeCameraRun:
    """The scenario's free-camera problem as plain values: the loop :func:`vsredund.build.build_loop` builds
    (the one assembly), lowered. ValueError when the kernel cannot run it (:func:`unsupported`)."""
    from vsredund.build import build_loop

    reason = unsupported(scenario)
    if reason is not None:
        raise ValueError(f"{scenario.label}: the compiled kernel cannot run this scenario: {reason}")
    return lower(build_loop(scenario))
