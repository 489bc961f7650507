"""Rerun recording of a servo run: a :class:`~vsredund.servo.ServoObserver` that streams every iteration.

Each run gets its own :class:`rerun.RecordingStream` (application id ``vsredund``, recording named after
the scenario), never the global one, and a default blueprint laid out like the paper's Fig. 2/3. Sinks
(:meth:`RerunObserver.for_run`): an ``.rrd`` file (no viewer needed), a freshly spawned viewer (needs a
display; without one a :class:`VsredundError` says what to do instead), or a running viewer at an address.

Timelines: ``iteration`` (sequence, k) and ``time`` (duration, k·dt seconds).

Entity paths (stable; ``<b>`` is a 4-digit block index, ``<link>`` the plant's link name escaped)::

    world                                  ViewCoordinates (static): RIGHT_HAND_Y_DOWN for the free camera
                                           (world = target frame), RIGHT_HAND_Z_UP for arms
    world/target                           the target square, LineStrips3D in the target frame (static);
                                           for arms the Transform3D T_world_target (static)
    world/camera                           Transform3D T_world_cam (vision frame: x right, y down, z forward)
    world/camera/image                     Pinhole (static, RDF, intrinsics K, resolution W×H) and, on rendered
                                           runs, the wrist image (EncodedImage, JPEG)
    world/camera/image/detected            Points2D, detected corners [px] (rendered runs only)
    world/camera/image/desired             Points2D, desired corners s* [px] (static)
    world/camera/image/current             Points2D, current features s [px]
    world/camera/image/trajectory/<b>      LineStrips2D, image trajectory of each point [px], one entity per
                                           block of TRAJECTORY_BLOCK iterations (each grows while current)
    world/camera_path/<b>                  LineStrips3D, camera centre path, same blocks
    world/robot/<link>                     Transform3D T_world_link (arms offering link poses)
    world/robot/<link>/mesh_<i>            Transform3D T_link_mesh + Mesh3D (static)
    plots/error                            Scalars (2N series e0…), e = s − s* (normalised coordinates)
    plots/error_norm                       Scalars, ‖e‖
    plots/switch_weight                    Scalars, λ̄(‖e‖) of eq 25
    plots/gain                             Scalars, λ of the iteration (the β schedule of eq 30 shows here)
    plots/velocity/total                   Scalars (vx vy vz wx wy wz), applied camera twist [m/s, rad/s]
    plots/velocity/main                    Scalars (6), main-task part
    plots/velocity/secondary               Scalars (6), secondary part P·g
    plots/joints/position                  Scalars (n), (q − q_min)/(q_max − q_min): 0 lower, 1 upper limit
    plots/joints/velocity                  Scalars (n), q̇/q̇_max: ±1 at the velocity limits
    info/scenario                          TextDocument (static): scenario name, description, file
    info/events                            TextLog at the last iteration: outcome and events

The scalar values are the trajectory's columns, unchanged (float64), so they equal trajectory.csv.

Image coordinates. Everything 2-D is in pixels of the camera's pinhole model. Rendered runs use the
plant's camera (``plant.camera``, a :class:`~vsredund.vision.camera.PinholeCamera`) or, failing that, the
scenario's ``[camera] fovy/width/height``. The free camera has no image: its normalised features are
drawn through that same *virtual* pinhole (u = f·x + cx, v = f·y + cy, defaults 60°, 320×240), so image
view and 3-D frustum agree and the layout is the same for every plant.

What the observer reads from the plant (duck-typed; whatever is missing is skipped):

* free camera: ``plant.T_cam_target`` (4×4, the state after ``apply``); the world is the target frame.
* arms: ``plant.T_world_cam`` (4×4, vision convention, the pose of the last ``measure()``) and
  ``plant.T_world_target`` (4×4, read once);
  ``plant.link_meshes()`` → sequence of ``(link_name, vertices (V×3) m, faces (F×3) int, T_link_mesh 4×4)``
  and optionally a fifth element, the mesh's RGB colour (0–255; grey without), called once;
  ``plant.link_poses(q)`` → mapping ``link_name → T_world_link`` (4×4) at joint positions q, called each
  iteration with the measured q;
  optional ``plant.camera`` (PinholeCamera) for the intrinsics.

Overhead. Each iteration only copies the trajectory row and the poses into a buffer (and, on rendered
runs, logs the JPEG image and the detected corners). Scalars, transforms, current points and the
trajectory blocks (built with numpy indexing into ready Arrow arrays) go out with ``send_columns`` every
``flush_interval_s`` of wall time (0.1 s) or ``flush_rows`` rows, and at the end (the robot's link
transforms every LINK_FLUSH_INTERVAL_S, 0.5 s: one chunk per link each time): a live viewer lags by
at most that. Measured: about +20 µs per free-camera iteration plus ~15 ms per run (set-up, closing the
file); a rendered Panda loop +5 to +22 % at 320×240 and 640×480 (JPEG encoding, and Rerun's writer threads
sharing the two cores with the software rasteriser: the figure varies with the load). The Panda's
links add ~30 µs per kinematic iteration, ~0.1 ms per rendered one, ~1 kB per iteration and ~64 kB of
meshes once.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

from vsredund.config import Scenario
from vsredund.control.controller import ControlStep
from vsredund.errors import VsredundError
from vsredund.plant import Measurement
from vsredund.servo import ServoLoop
from vsredund.spatial import inverse
from vsredund.trajectory import TWIST, Trajectory, column_names
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.features import square_corners

APPLICATION_ID = "vsredund"

WORLD = "world"
TARGET = "world/target"
CAMERA = "world/camera"
IMAGE = "world/camera/image"
DETECTED = "world/camera/image/detected"
DESIRED = "world/camera/image/desired"
CURRENT = "world/camera/image/current"
IMAGE_TRAJECTORY = "world/camera/image/trajectory"
CAMERA_PATH = "world/camera_path"
ROBOT = "world/robot"
ERROR = "plots/error"
ERROR_NORM = "plots/error_norm"
SWITCH_WEIGHT = "plots/switch_weight"
GAIN = "plots/gain"
VELOCITY_TOTAL = "plots/velocity/total"
VELOCITY_MAIN = "plots/velocity/main"
VELOCITY_SECONDARY = "plots/velocity/secondary"
JOINT_POSITION = "plots/joints/position"
JOINT_VELOCITY = "plots/joints/velocity"
SCENARIO_INFO = "info/scenario"
EVENTS = "info/events"

TRAJECTORY_BLOCK = 64  # iterations per trajectory entity: bounded data per iteration, exact when scrubbing
JPEG_QUALITY = 80
IMAGE_PLANE_DISTANCE_M = 0.1  # frustum depth drawn in the 3-D view
# Link transforms go out less often than the rest: one chunk per link per flush, and on a rendered loop
# (~5 rows per 0.1 s flush) the chunks' fixed cost would double the file and take ~3 % of the loop.
LINK_FLUSH_INTERVAL_S = 0.5

# Matches vsredund.record.plots: point p and twist component i get the same colour in both outputs.
_COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75))
_GREY = (200, 200, 205)

DEFAULT_GRPC_PORT = 9876


def grpc_url(addr: str) -> str:
    """A Rerun gRPC URL from ``host:port``, ``:port``, a bare port or a full ``rerun+http://…`` URL."""
    if "://" in addr:
        return addr
    host, _, port = addr.rpartition(":") if ":" in addr else ("", "", addr)
    if not port.isdigit():
        raise VsredundError(f"--connect {addr!r}: expected HOST:PORT (e.g. 127.0.0.1:{DEFAULT_GRPC_PORT}) or a URL")
    return f"rerun+http://{host or '127.0.0.1'}:{port}/proxy"


def default_blueprint(*, has_joints: bool) -> rrb.Blueprint:
    """The paper's figure as views: image + 3-D | errors, ‖e‖ with λ̄, λ | velocities | joints (arms)."""
    columns: list[rrb.Container] = [
        rrb.Vertical(
            rrb.Spatial2DView(name="image: trajectories, current, desired", origin=IMAGE),
            rrb.Spatial3DView(name="3-D", origin=WORLD),
        ),
        rrb.Vertical(
            rrb.TimeSeriesView(name="point errors e_i", origin=ERROR),
            rrb.TimeSeriesView(
                name="‖e‖ and λ̄",
                origin="/",
                contents=[ERROR_NORM, SWITCH_WEIGHT],
            ),
            rrb.TimeSeriesView(name="gain λ", origin=GAIN),
        ),
        rrb.Vertical(
            rrb.TimeSeriesView(name="total camera velocity", origin=VELOCITY_TOTAL),
            rrb.TimeSeriesView(name="main task", origin=VELOCITY_MAIN),
            rrb.TimeSeriesView(name="secondary task (P g)", origin=VELOCITY_SECONDARY),
        ),
    ]
    if has_joints:
        columns.append(
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="joint positions (0 lower, 1 upper limit)",
                    origin=JOINT_POSITION,
                    axis_y=rrb.ScalarAxis(range=(-0.05, 1.05)),
                ),
                rrb.TimeSeriesView(
                    name="joint velocities (±1 at the limit)",
                    origin=JOINT_VELOCITY,
                    axis_y=rrb.ScalarAxis(range=(-1.05, 1.05)),
                ),
            )
        )
    return rrb.Blueprint(
        rrb.Horizontal(*columns, column_shares=[1.4, 1.0, 1.0, 1.0][: len(columns)]),
        rrb.TimePanel(timeline="iteration"),
        collapse_panels=False,
    )


def _no_display_message(scenario_name: str) -> str:
    return (
        "cannot spawn a Rerun viewer: no display here (neither DISPLAY nor WAYLAND_DISPLAY is set). "
        f"Record to a file instead — `vsredund run {scenario_name} --rerun {scenario_name}.rrd` — and open it "
        f"where a display exists with `rerun {scenario_name}.rrd` (or `vsredund replay {scenario_name}.rrd`), "
        "or stream to a viewer running elsewhere with `--connect HOST:PORT`"
    )


def _attr(obj: object, name: str) -> Any:
    """An attribute or the result of a method of that name (None when absent)."""
    value = getattr(obj, name, None)
    return value() if callable(value) else value


def _sink_setup(
    rec: rr.RecordingStream,
    scenario_name: str,
    rrd_path: Path | None,
    spawn: bool,
    connect: str | None,
    blueprint: rrb.Blueprint,
) -> None:
    from vsredund.commands.replay import display_available

    if spawn and not display_available():
        raise VsredundError(_no_display_message(scenario_name))
    sinks: list[Any] = []
    if rrd_path is not None:
        rrd_path = Path(rrd_path)
        if rrd_path.parent != Path() and not rrd_path.parent.is_dir():
            raise VsredundError(f"--rerun {rrd_path}: the folder {rrd_path.parent} does not exist")
        sinks.append(rr.FileSink(str(rrd_path)))
    if spawn:
        try:
            rec.spawn(port=DEFAULT_GRPC_PORT, connect=False)  # this stream, not the (absent) global one
        except Exception as exc:  # rerun raises plain RuntimeErrors; the user needs the reason, not a traceback
            raise VsredundError(
                f"cannot spawn a Rerun viewer ({exc}); record to a file instead with "
                f"`vsredund run {scenario_name} --rerun {scenario_name}.rrd`, or stream with `--connect HOST:PORT`"
            ) from None
        sinks.append(rr.GrpcSink(grpc_url(str(DEFAULT_GRPC_PORT))))
    if connect is not None:
        sinks.append(rr.GrpcSink(grpc_url(connect)))
    if not sinks:
        raise VsredundError("a Rerun recording needs a sink: a .rrd path, spawn=True or connect=ADDR")
    rec.set_sinks(*sinks, default_blueprint=blueprint)


class _Arrow:
    """A ready Arrow array as a Rerun component batch (``ComponentBatchLike``), skipping Python conversions."""

    __slots__ = ("array",)

    def __init__(self, array: Any) -> None:
        self.array = array

    def as_arrow_array(self) -> Any:
        return self.array


def _arrow_types() -> tuple[Any, Any, Any]:
    """The Arrow types Rerun uses for Mat3x3 and 2-D/3-D line strips (taken from its own conversions)."""
    mat = rr.components.TransformMat3x3Batch([np.eye(3)]).as_arrow_array().type
    strip2 = rr.components.LineStrip2DBatch([[[0.0, 0.0]]]).as_arrow_array().type
    strip3 = rr.components.LineStrip3DBatch([[[0.0, 0.0, 0.0]]]).as_arrow_array().type
    return mat, strip2, strip3


class _Blocks:
    """Growing polylines (one per point) split into blocks of TRAJECTORY_BLOCK iterations, one entity each.

    The row of iteration k in block k // B holds each line from the block's start (and the previous point,
    so that blocks join) up to k: the data per iteration is bounded, and scrubbing back in time shows
    exactly the path so far. Sent as columns, built with numpy indexing (no per-strip Python objects)."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        base: str,
        capacity: int,
        n_lines: int,
        dim: int,
        style: Any,
        descriptor: Any,
        strip_type: Any,
    ) -> None:
        self.rec, self.base, self.n_lines, self.dim = rec, base, n_lines, dim
        self.style, self.descriptor, self.strip_type = style, descriptor, strip_type
        self.points = np.zeros((capacity, n_lines, dim), dtype=np.float32)
        self.paths: dict[int, str] = {}

    def send(self, ks: NDArray[np.int64], times_s: NDArray[np.float64]) -> None:
        """Rows for iterations ks (consecutive, ascending) whose points are already in ``points``."""
        blocks = ks // TRAJECTORY_BLOCK
        n, flat = self.n_lines, self.points.reshape(-1, self.dim)
        strip_type = self.strip_type
        point_type = strip_type.value_type
        for block in np.unique(blocks):
            rows = np.flatnonzero(blocks == block)
            path = self.paths.get(int(block))
            if path is None:
                path = self.paths[int(block)] = f"{self.base}/{int(block):04d}"  # once per block
                self.rec.log(path, self.style, static=True)
            k = ks[rows]
            starts = np.maximum(int(block) * TRAJECTORY_BLOCK - 1, 0)
            lengths = np.repeat(k - starts + 1, n)  # (rows × lines)
            base = np.tile(starts * n + np.arange(n), len(k))
            offsets = np.zeros(len(lengths) + 1, dtype=np.int32)
            np.cumsum(lengths, out=offsets[1:])
            within = np.arange(offsets[-1]) - np.repeat(offsets[:-1], lengths)
            index = np.repeat(base, lengths) + n * within
            values = pa.FixedSizeListArray.from_arrays(pa.array(flat[index].ravel()), type=point_type)
            strips = pa.ListArray.from_arrays(pa.array(offsets), values, type=strip_type)
            times = [rr.TimeColumn("iteration", sequence=k), rr.TimeColumn("time", duration=times_s[rows])]
            column = rr.ComponentColumn(self.descriptor, _Arrow(strips), lengths=np.full(len(k), n))
            self.rec.send_columns(path, times, [column])


class RerunObserver:
    """Logs a servo run to Rerun; build it with :meth:`for_run`, then set it as ``loop.observer``."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        loop: ServoLoop,
        camera: PinholeCamera,
        corners_target: NDArray[np.float64],
        *,
        flush_interval_s: float = 0.1,
        flush_rows: int = 256,
        jpeg_quality: int = JPEG_QUALITY,
    ) -> None:
        self.rec = rec
        self.dt_s = loop.dt_s
        self.flush_interval_s = flush_interval_s
        self.jpeg_quality = jpeg_quality
        plant = loop.plant
        self._plant = plant
        k_features = loop.s_star.shape[0]
        self.n_points = k_features // 2
        n = plant.n_dof
        self.is_arm = loop.joint_names is not None
        columns = column_names(k_features, n if self.is_arm else None)
        index = {name: i for i, name in enumerate(columns)}

        # Column slices of a trajectory row, resolved once.
        self._c_iteration, self._c_time = index["iteration"], index["time"]
        self._c_norm, self._c_switch, self._c_gain = index["error_norm"], index["switch_weight"], index["gain"]
        self._c_e = slice(index["e0"], index["e0"] + k_features)
        self._c_s = slice(index["s0"], index["s0"] + k_features)
        self._c_twist = slice(index["vx"], index["vx"] + 6)
        self._c_main = slice(index["main_vx"], index["main_vx"] + 6)
        self._c_sec = slice(index["sec_vx"], index["sec_vx"] + 6)
        if self.is_arm:
            self._c_q = slice(index["q_1"], index["q_1"] + n)
            self._c_qdot = slice(index["qdot_1"], index["qdot_1"] + n)
            has_limits = loop.q_min is not None and loop.q_max is not None
            self._q_offset: NDArray[np.float64] | float = loop.q_min if loop.q_min is not None and has_limits else 0.0
            self._q_span: NDArray[np.float64] | float = (
                loop.q_max - loop.q_min if loop.q_min is not None and loop.q_max is not None and has_limits else 1.0
            )
            self._qdot_scale = loop.qdot_max if loop.qdot_max is not None else 1.0

        self._f_px = camera.f_px
        self._c_px = camera.principal_point_px.astype(np.float32)
        self._mat_type, strip2_type, strip3_type = _arrow_types()

        # Where the camera pose comes from (module docstring): the arm's pose of the last measure(), or the
        # free camera's state, which apply() has already advanced when on_iteration runs — hence the lag.
        self._pose: Callable[[], NDArray[np.float64]] | None = None
        self._pose_after_apply = False
        if getattr(plant, "T_world_cam", None) is not None:
            self._pose = lambda: np.asarray(_attr(plant, "T_world_cam"), dtype=np.float64)
        elif getattr(plant, "T_cam_target", None) is not None:
            self._pose = lambda: inverse(np.asarray(_attr(plant, "T_cam_target"), dtype=np.float64))
            self._pose_after_apply = True
        self._next_pose = self._pose() if self._pose_after_apply and self._pose is not None else None
        link_poses = getattr(plant, "link_poses", None)
        self._link_poses = (
            link_poses if callable(link_poses) and callable(getattr(plant, "link_meshes", None)) else None
        )
        self._link_names: list[str] = []
        self._link_paths: list[str] = []

        capacity = loop.max_iterations
        point_colors = [_COLORS[p % len(_COLORS)] for p in range(self.n_points)]
        self._image_blocks = _Blocks(
            rec,
            IMAGE_TRAJECTORY,
            capacity,
            self.n_points,
            2,
            rr.LineStrips2D.from_fields(colors=point_colors, radii=[1.0]),
            rr.LineStrips2D.descriptor_strips(),
            strip2_type,
        )
        self._path_blocks = _Blocks(
            rec,
            CAMERA_PATH,
            capacity,
            1,
            3,
            rr.LineStrips3D.from_fields(colors=[(90, 90, 90)], radii=[0.002]),
            rr.LineStrips3D.descriptor_strips(),
            strip3_type,
        )

        self._flush_rows = flush_rows
        self._rows = np.zeros((flush_rows, len(columns)))
        self._poses = np.zeros((flush_rows, 4, 4))
        self._link_buf: NDArray[np.float64] | None = None
        self._link_ks = np.zeros(flush_rows, dtype=np.int64)
        self._link_count = 0
        self._last_link_flush = time.perf_counter()
        self._count = 0
        self._last_flush = time.perf_counter()
        self._encode: Callable[[NDArray[np.uint8]], bytes] | None = None
        self._image_ks: list[int] = []
        self._image_blobs: list[bytes] = []
        self._corner_ks: list[int] = []
        self._corners: list[NDArray[np.float64]] = []
        self._closed = False

        self._log_static(loop, camera, corners_target, point_colors)

    # -- construction --------------------------------------------------------------------------------

    @classmethod
    def for_run(
        cls,
        scenario: Scenario,
        loop: ServoLoop,
        rrd_path: Path | str | None = None,
        spawn: bool = False,
        connect: str | None = None,
        **kwargs: Any,
    ) -> RerunObserver:
        """A recording of `scenario` run by `loop`, sent to the given sinks (any combination)."""
        rec = rr.RecordingStream(APPLICATION_ID)
        blueprint = default_blueprint(has_joints=loop.joint_names is not None)
        _sink_setup(rec, scenario.name, None if rrd_path is None else Path(rrd_path), spawn, connect, blueprint)
        rec.send_recording_name(scenario.name)
        camera = getattr(loop.plant, "camera", None)
        if not isinstance(camera, PinholeCamera):
            camera = PinholeCamera(scenario.width_px, scenario.height_px, scenario.fovy_deg)
        corners = getattr(loop.plant, "corners_target", None)
        if corners is None:
            corners = square_corners(scenario.target_side_m)
        observer = cls(rec, loop, camera, np.asarray(corners, dtype=np.float64), **kwargs)
        where = f"\n\nfile: `{scenario.path}`" if scenario.path is not None else ""
        rec.log(
            SCENARIO_INFO,
            rr.TextDocument(f"# {scenario.name}\n\n{scenario.description}{where}", media_type="text/markdown"),
            static=True,
        )
        return observer

    def _log_static(
        self,
        loop: ServoLoop,
        camera: PinholeCamera,
        corners_target: NDArray[np.float64],
        point_colors: list[tuple[int, int, int]],
    ) -> None:
        rec = self.rec
        up = rr.ViewCoordinates.RIGHT_HAND_Z_UP if self.is_arm else rr.ViewCoordinates.RIGHT_HAND_Y_DOWN
        rec.log(WORLD, up, static=True)
        T_world_target = getattr(self._plant, "T_world_target", None)
        if T_world_target is not None:
            T = np.asarray(T_world_target, dtype=np.float64)
            rec.log(TARGET, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
        square = np.vstack([corners_target, corners_target[:1]])
        rec.log(TARGET, rr.LineStrips3D([square], colors=[(20, 20, 20)], radii=[0.002]), static=True)
        rec.log(
            IMAGE,
            rr.Pinhole(
                image_from_camera=camera.K,
                resolution=[camera.width_px, camera.height_px],
                camera_xyz=rr.ViewCoordinates.RDF,
                image_plane_distance=IMAGE_PLANE_DISTANCE_M,
            ),
            static=True,
        )
        desired = loop.s_star.reshape(-1, 2) * self._f_px + self._c_px
        labels = [f"{p + 1}*" for p in range(self.n_points)]
        rec.log(DESIRED, rr.Points2D(desired, colors=point_colors, radii=[4.0], labels=labels), static=True)
        rec.log(CURRENT, rr.Points2D.from_fields(colors=point_colors, radii=[3.0]), static=True)
        rec.log(DETECTED, rr.Points2D.from_fields(colors=[(255, 0, 255)], radii=[2.0]), static=True)

        rec.log(ERROR, rr.SeriesLines(names=[f"e{i}" for i in range(2 * self.n_points)]), static=True)
        rec.log(ERROR_NORM, rr.SeriesLines(names=["‖e‖"], colors=[(0, 0, 0)]), static=True)
        rec.log(SWITCH_WEIGHT, rr.SeriesLines(names=["λ̄"], colors=[(214, 39, 40)]), static=True)
        rec.log(GAIN, rr.SeriesLines(names=["λ"], colors=[(31, 119, 180)]), static=True)
        for path, prefix in ((VELOCITY_TOTAL, ""), (VELOCITY_MAIN, "main "), (VELOCITY_SECONDARY, "sec ")):
            rec.log(path, rr.SeriesLines(names=[prefix + c for c in TWIST], colors=list(_COLORS)), static=True)
        if self.is_arm:
            names = list(loop.joint_names or ())
            rec.log(JOINT_POSITION, rr.SeriesLines(names=names), static=True)
            rec.log(JOINT_VELOCITY, rr.SeriesLines(names=[f"{j} q̇" for j in names]), static=True)
        if self._link_poses is not None:
            self._log_robot_meshes()

    def _log_robot_meshes(self) -> None:
        meshes: Sequence[tuple[Any, ...]] = self._plant.link_meshes()  # type: ignore[attr-defined]
        count: dict[str, int] = {}
        for name, vertices, faces, T_link_mesh, *color in meshes:
            link_path = f"{ROBOT}/{rr.escape_entity_path_part(name)}"
            if name not in count:
                count[name] = 0
                self._link_names.append(name)
                self._link_paths.append(link_path)
            path = f"{link_path}/mesh_{count[name]}"
            count[name] += 1
            T = np.asarray(T_link_mesh, dtype=np.float64)
            self.rec.log(path, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
            vertices, faces = np.asarray(vertices, dtype=np.float32), np.asarray(faces, dtype=np.uint32)
            mesh = rr.Mesh3D(
                vertex_positions=vertices,
                triangle_indices=faces,
                vertex_normals=_vertex_normals(vertices, faces),  # without normals Rerun draws meshes unlit
                albedo_factor=color[0] if color else _GREY,
            )
            self.rec.log(path, mesh, static=True)
        self._link_buf = np.zeros((self._flush_rows, len(self._link_names), 4, 4))

    # -- per iteration --------------------------------------------------------------------------------

    def on_iteration(self, k: int, measurement: Measurement, step: ControlStep, row: NDArray[np.float64]) -> None:
        i = self._count
        self._rows[i] = row
        if self._pose is not None:
            if self._pose_after_apply:
                self._poses[i] = self._next_pose
                self._next_pose = self._pose()
            else:
                self._poses[i] = self._pose()
        if self._link_buf is not None:
            poses = self._link_poses(measurement.q)  # type: ignore[misc]
            j = self._link_count
            self._link_ks[j] = k
            buf = self._link_buf[j]
            for j, name in enumerate(self._link_names):
                buf[j] = poses[name]
            self._link_count += 1
        # Images and detected corners are buffered like the scalars and sent as columns in flush(): one
        # Rerun call per flush instead of two (plus two set_time) per iteration.
        if measurement.image is not None:
            if self._encode is None:
                self._encode = _jpeg_encoder(self.jpeg_quality)
            self._image_ks.append(k)
            self._image_blobs.append(self._encode(measurement.image))
        if measurement.corners_px is not None:
            self._corner_ks.append(k)
            self._corners.append(measurement.corners_px)
        self._count = i + 1
        full = self._flush_rows in (self._count, self._link_count)
        if full or time.perf_counter() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def _transforms(self, path: str, times: list[Any], T: NDArray[np.float64]) -> None:
        columns = rr.Transform3D.columns(translation=T[:, :3, 3])
        mats = np.ascontiguousarray(T[:, :3, :3].transpose(0, 2, 1), dtype=np.float32).ravel()  # column-major
        mat = pa.FixedSizeListArray.from_arrays(pa.array(mats), type=self._mat_type)
        self.rec.send_columns(
            path, times, [*columns, rr.ComponentColumn(rr.Transform3D.descriptor_mat3x3(), _Arrow(mat))]
        )

    def flush(self, *, links: bool = False) -> None:
        """Send the buffered rows (scalars, transforms, points, trajectories) as columns; the link transforms
        when ``links``, their buffer is full or LINK_FLUSH_INTERVAL_S has passed since they were last sent."""
        if self._link_buf is not None and (
            links
            or self._link_count == self._flush_rows
            or time.perf_counter() - self._last_link_flush >= LINK_FLUSH_INTERVAL_S
        ):
            self._flush_links()
        b = self._count
        if b == 0:
            return
        send, rows = self.rec.send_columns, self._rows[:b]
        ks = rows[:, self._c_iteration].astype(np.int64)
        times_s = rows[:, self._c_time]
        times = [rr.TimeColumn("iteration", sequence=ks), rr.TimeColumn("time", duration=times_s)]
        send(ERROR, times, rr.Scalars.columns(scalars=rows[:, self._c_e]))
        send(ERROR_NORM, times, rr.Scalars.columns(scalars=rows[:, self._c_norm]))
        send(SWITCH_WEIGHT, times, rr.Scalars.columns(scalars=rows[:, self._c_switch]))
        send(GAIN, times, rr.Scalars.columns(scalars=rows[:, self._c_gain]))
        send(VELOCITY_TOTAL, times, rr.Scalars.columns(scalars=rows[:, self._c_twist]))
        send(VELOCITY_MAIN, times, rr.Scalars.columns(scalars=rows[:, self._c_main]))
        send(VELOCITY_SECONDARY, times, rr.Scalars.columns(scalars=rows[:, self._c_sec]))
        if self.is_arm:
            q = (rows[:, self._c_q] - self._q_offset) / self._q_span
            send(JOINT_POSITION, times, rr.Scalars.columns(scalars=q))
            send(JOINT_VELOCITY, times, rr.Scalars.columns(scalars=rows[:, self._c_qdot] / self._qdot_scale))

        px = rows[:, self._c_s].reshape(b, self.n_points, 2) * self._f_px + self._c_px
        send(CURRENT, times, rr.Points2D.columns(positions=px.reshape(-1, 2)).partition(np.full(b, self.n_points)))
        self._image_blocks.points[ks] = px
        self._image_blocks.send(ks, times_s)
        if self._pose is not None:
            T = self._poses[:b]
            self._transforms(CAMERA, times, T)
            self._path_blocks.points[ks, 0] = T[:, :3, 3]
            self._path_blocks.send(ks, times_s)
        if self._image_blobs:
            send(
                IMAGE,
                self._times(np.array(self._image_ks, dtype=np.int64)),
                rr.EncodedImage.columns(blob=self._image_blobs, media_type=["image/jpeg"] * len(self._image_blobs)),
            )
            self._image_ks, self._image_blobs = [], []
        if self._corners:
            send(
                DETECTED,
                self._times(np.array(self._corner_ks, dtype=np.int64)),
                rr.Points2D.columns(positions=np.concatenate(self._corners)).partition(np.full(len(self._corners), 4)),
            )
            self._corner_ks, self._corners = [], []
        self._count = 0
        self._last_flush = time.perf_counter()

    def _times(self, ks: NDArray[np.int64]) -> list[Any]:
        return [rr.TimeColumn("iteration", sequence=ks), rr.TimeColumn("time", duration=ks * self.dt_s)]

    def _flush_links(self) -> None:
        b, self._last_link_flush = self._link_count, time.perf_counter()
        if b == 0 or self._link_buf is None:
            return
        ks = self._link_ks[:b].copy()  # Rerun may keep a view of the array: the buffer is reused
        times = [rr.TimeColumn("iteration", sequence=ks), rr.TimeColumn("time", duration=ks * self.dt_s)]
        for j, path in enumerate(self._link_paths):
            self._transforms(path, times, self._link_buf[:b, j])
        self._link_count = 0

    def on_finish(self, trajectory: Trajectory) -> None:
        self.flush(links=True)
        if len(trajectory):
            last = int(trajectory.data[-1, self._c_iteration])
            self.rec.set_time("iteration", sequence=last)
            self.rec.set_time("time", duration=last * self.dt_s)
        if trajectory.converged:
            status, level = "converged", rr.TextLogLevel.INFO
        else:
            status = f"stopped: {trajectory.stop_reason}" if trajectory.stop_reason else "not converged"
            level = rr.TextLogLevel.WARN
        self.rec.log(EVENTS, rr.TextLog(f"{status} after {len(trajectory)} iterations", level=level))
        for event in trajectory.events:
            self.rec.log(EVENTS, rr.TextLog(event, level=rr.TextLogLevel.INFO))
        self.close()

    def close(self) -> None:
        """Flush everything to the sinks and finish the file (its footer); idempotent."""
        if self._closed:
            return
        self._closed = True
        self.flush(links=True)
        try:
            self.rec.flush(timeout_sec=10.0)
        except RuntimeError as exc:  # e.g. no viewer at the --connect address: the run itself is fine, say so
            print(f"vsredund: warning: the Rerun recording was not fully delivered: {exc}", file=sys.stderr)
        self.rec.disconnect()


def _vertex_normals(vertices: NDArray[np.float32], faces: NDArray[np.uint32]) -> NDArray[np.float32]:
    """Area-weighted unit vertex normals (smooth shading) of a triangle mesh; zero for unused vertices."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    face_normals = np.cross(b - a, c - a)  # length = 2 × area: larger triangles weigh more
    normals = np.zeros_like(vertices)
    for i in range(3):
        np.add.at(normals, faces[:, i], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def _jpeg_encoder(quality: int) -> Callable[[NDArray[np.uint8]], bytes]:
    """RGB uint8 → JPEG bytes with OpenCV (a dependency of vsredund; faster than Rerun's Pillow path)."""
    import cv2

    params = [int(cv2.IMWRITE_JPEG_QUALITY), int(quality)]

    def encode(image: NDArray[np.uint8]) -> bytes:
        # cvtColor (SIMD) makes the BGR copy imencode wants ~10× faster than a reversed-view copy
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR), params)
        if not ok:
            raise VsredundError(f"OpenCV could not JPEG-encode a {image.shape} image for Rerun")
        return bytes(buf)

    return encode
