"""RerunObserver: a :class:`~vsredund.servo.ServoObserver` that streams every iteration of a run to Rerun.

:meth:`RerunObserver.for_run` opens the stream and its sinks (:mod:`vsredund.record.rerun.sinks`) from the
scenario alone; the loop then calls ``on_start`` (the plant's :class:`~vsredund.plant.PlantInfo` and the
trajectory's column names: the static content is logged), ``on_iteration`` per row and ``on_finish``.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from vsredund.errors import VsredundError
from vsredund.plant import LinkGeometry, PlantInfo
from vsredund.record.rerun.blueprint import default_blueprint
from vsredund.record.rerun.columns import Blocks, arrow_types, send_transforms
from vsredund.record.rerun.paths import (
    CAMERA,
    CAMERA_PATH,
    COLORS,
    CURRENT,
    DESIRED,
    DETECTED,
    ERROR,
    ERROR_NORM,
    EVENTS,
    FEATURES,
    GAIN,
    IMAGE,
    IMAGE_TRAJECTORY,
    JOINT_POSITION,
    JOINT_VELOCITY,
    JPEG_QUALITY,
    LINK_FLUSH_INTERVAL_S,
    SCENARIO_INFO,
    SWITCH_WEIGHT,
    VELOCITY_MAIN,
    VELOCITY_SECONDARY,
    VELOCITY_TOTAL,
)
from vsredund.record.rerun.sinks import open_stream
from vsredund.record.rerun.static import log_robot_meshes, log_scene
from vsredund.spatial import inverse
from vsredund.trajectory import (
    E_PREFIX,
    Q_PREFIX,
    QDOT_PREFIX,
    S_PREFIX,
    TWIST,
    Trajectory,
    indexed_columns,
)
from vsredund.vision.camera import PinholeCamera

if TYPE_CHECKING:  # types only: the recorder does not depend on the loop or the config at run time
    from vsredund.config import Scenario
    from vsredund.servo import Iteration, TaskShape

__all__ = ["RerunObserver"]


class RerunObserver:
    """Logs a servo run to Rerun; build it with :meth:`for_run` and pass it in ``observers=``."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        *,
        dt_s: float,
        default_camera: PinholeCamera,
        capacity: int,
        flush_interval_s: float = 0.1,
        flush_rows: int = 256,
        link_flush_interval_s: float = LINK_FLUSH_INTERVAL_S,
        jpeg_quality: int = JPEG_QUALITY,
    ) -> None:
        """`default_camera`: the pinhole drawn where the plant has none (the free camera's virtual one);
        `capacity`: the expected number of iterations (the trajectories grow past it)."""
        self.rec = rec
        self.dt_s = dt_s
        self.flush_interval_s = flush_interval_s
        self.link_flush_interval_s = link_flush_interval_s
        self.jpeg_quality = jpeg_quality
        self._default_camera = default_camera
        self._capacity = capacity
        self._flush_rows = flush_rows
        self._mat_type, self._strip2_type, self._strip3_type = arrow_types()
        self._encode: Callable[[NDArray[np.uint8]], bytes] | None = None
        self._started = False
        self._closed = False

    @classmethod
    def for_run(
        cls,
        scenario: Scenario,
        *,
        rrd_path: Path | str | None = None,
        spawn: bool = False,
        connect: str | None = None,
        **kwargs: Any,
    ) -> RerunObserver:
        """A recording of `scenario`, sent to the given sinks (any combination); `kwargs` go to the
        constructor (flush_interval_s, flush_rows, link_flush_interval_s, jpeg_quality)."""
        blueprint = default_blueprint(has_joints=scenario.plant.is_arm)
        rec = open_stream(
            scenario.name,
            blueprint,
            rrd_path=None if rrd_path is None else Path(rrd_path),
            spawn=spawn,
            connect=connect,
        )
        cam = scenario.camera
        observer = cls(
            rec,
            dt_s=scenario.dt_s,
            default_camera=PinholeCamera(cam.width_px, cam.height_px, cam.fovy_deg),
            capacity=scenario.max_iterations,
            **kwargs,
        )
        where = f"\n\nfile: `{scenario.path}`" if scenario.path is not None else ""
        rec.log(
            SCENARIO_INFO,
            rr.TextDocument(f"# {scenario.name}\n\n{scenario.description}{where}", media_type="text/markdown"),
            static=True,
        )
        return observer

    # -- start: what the plant is ------------------------------------------------------------------------

    def on_start(self, info: PlantInfo, columns: Sequence[str], task: TaskShape) -> None:
        index = {name: i for i, name in enumerate(columns)}
        n_features = len(task.names)
        # the image views (current, desired, trajectories) exist only for a task whose features are image points
        self.n_points = n_features // 2 if task.image_points else 0
        self.is_arm = info.joints is not None
        # Column indices of a trajectory row, resolved once by name.
        self._c_iteration, self._c_time = index["iteration"], index["time"]
        self._c_norm, self._c_switch, self._c_gain = index["error_norm"], index["switch_weight"], index["gain"]
        self._c_e = [index[c] for c in indexed_columns(E_PREFIX, n_features)]
        self._c_s = [index[c] for c in indexed_columns(S_PREFIX, n_features)]
        self._c_twist = [index[c] for c in TWIST]
        self._c_main = [index[f"main_{c}"] for c in TWIST]
        self._c_sec = [index[f"sec_{c}"] for c in TWIST]
        if info.joints is not None:
            n = len(info.joints.names)
            self._c_q = [index[c] for c in indexed_columns(Q_PREFIX, n)]
            self._c_qdot = [index[c] for c in indexed_columns(QDOT_PREFIX, n)]
            self._q_min = info.joints.q_min_rad
            self._q_span = info.joints.q_max_rad - info.joints.q_min_rad
            self._qdot_max = info.joints.qdot_max_rad_s

        camera = info.camera if info.camera is not None else self._default_camera
        self._f_px = camera.f_px
        self._c_px = camera.principal_point_px.astype(np.float32)
        self._point_colors = [COLORS[p % len(COLORS)] for p in range(self.n_points)]
        self._image_blocks = Blocks(
            self.rec,
            IMAGE_TRAJECTORY,
            self._capacity,
            self.n_points,
            2,
            rr.LineStrips2D.from_fields(colors=self._point_colors, radii=[1.0]),
            rr.LineStrips2D.descriptor_strips(),
            self._strip2_type,
        )
        self._path_blocks = Blocks(
            self.rec,
            CAMERA_PATH,
            self._capacity,
            1,
            3,
            rr.LineStrips3D.from_fields(colors=[(90, 90, 90)], radii=[0.002]),
            rr.LineStrips3D.descriptor_strips(),
            self._strip3_type,
        )

        rows = self._flush_rows
        self._rows = np.zeros((rows, len(columns)))
        self._poses = np.zeros((rows, 4, 4))
        self._count = 0
        self._last_flush = time.perf_counter()
        self._image_ks: list[int] = []
        self._image_blobs: list[bytes] = []
        self._corner_ks: list[int] = []
        self._corners: list[NDArray[np.float64]] = []
        self._links: LinkGeometry | None = info.links
        self._link_names: list[str] = []
        self._link_paths: list[str] = []
        self._link_buf: NDArray[np.float64] | None = None
        self._link_ks = np.zeros(rows, dtype=np.int64)
        self._link_count = 0
        self._last_link_flush = time.perf_counter()
        self._started = True
        log_scene(self.rec, info, camera, self._point_colors, task.names, is_arm=self.is_arm)
        if self.n_points:
            self._log_desired(task.s_star)
        if self._links is not None:
            self._link_names, self._link_paths = log_robot_meshes(self.rec, self._links)
            self._link_buf = np.zeros((self._flush_rows, len(self._link_names), 4, 4))

    def _log_desired(self, s_star: NDArray[np.float64]) -> None:
        desired = s_star.reshape(-1, 2) * self._f_px + self._c_px
        labels = [f"{p + 1}*" for p in range(self.n_points)]
        self.rec.log(DESIRED, rr.Points2D(desired, colors=self._point_colors, radii=[4.0], labels=labels), static=True)

    # -- per iteration --------------------------------------------------------------------------------

    def on_iteration(self, it: Iteration, row: NDArray[np.float64]) -> None:
        m, k, i = it.measurement, it.k, self._count
        self._rows[i] = row
        # the pose of measurement k; the free camera's world is the target frame (T_world_cam = T_cam_target⁻¹)
        self._poses[i] = m.T_world_cam if m.T_world_cam is not None else inverse(m.T_cam_target)
        if self._links is not None and self._link_buf is not None and m.q is not None:
            poses = self._links.poses(m.q)
            j = self._link_count
            self._link_ks[j] = k
            buf = self._link_buf[j]
            for j, name in enumerate(self._link_names):
                buf[j] = poses[name]
            self._link_count += 1
        # Images and detected corners are buffered like the scalars and sent as columns in flush(): one
        # Rerun call per flush instead of two (plus two set_time) per iteration.
        if m.image is not None:
            if self._encode is None:
                self._encode = _jpeg_encoder(self.jpeg_quality)
            self._image_ks.append(k)
            self._image_blobs.append(self._encode(m.image))
        if m.corners_px is not None:
            self._corner_ks.append(k)
            self._corners.append(m.corners_px)
        self._count = i + 1
        full = self._flush_rows in (self._count, self._link_count)
        if full or time.perf_counter() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def flush(self, *, links: bool = False) -> None:
        """Send the buffered rows (scalars, transforms, points, trajectories) as columns; the link transforms
        when ``links``, their buffer is full or link_flush_interval_s has passed since they were last sent."""
        if self._link_buf is not None and (
            links
            or self._link_count == self._flush_rows
            or time.perf_counter() - self._last_link_flush >= self.link_flush_interval_s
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
            q = (rows[:, self._c_q] - self._q_min) / self._q_span
            send(JOINT_POSITION, times, rr.Scalars.columns(scalars=q))
            send(JOINT_VELOCITY, times, rr.Scalars.columns(scalars=rows[:, self._c_qdot] / self._qdot_max))

        send(FEATURES, times, rr.Scalars.columns(scalars=rows[:, self._c_s]))
        if self.n_points:
            px = rows[:, self._c_s].reshape(b, self.n_points, 2) * self._f_px + self._c_px
            positions = rr.Points2D.columns(positions=px.reshape(-1, 2)).partition(np.full(b, self.n_points))
            send(CURRENT, times, positions)
            self._image_blocks.put(ks, px)
            self._image_blocks.send(ks, times_s)
        T = self._poses[:b]
        send_transforms(self.rec, CAMERA, times, T, self._mat_type)
        self._path_blocks.put(ks, T[:, None, :3, 3])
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
        for j, path in enumerate(self._link_paths):
            send_transforms(self.rec, path, self._times(ks), self._link_buf[:b, j], self._mat_type)
        self._link_count = 0

    # -- end ------------------------------------------------------------------------------------------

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
        """Flush everything to the sinks and finish the file (its footer); idempotent, and safe before
        ``on_start`` (a run that failed to start still leaves a valid file)."""
        if self._closed:
            return
        self._closed = True
        if self._started:
            self.flush(links=True)
        try:
            self.rec.flush(timeout_sec=10.0)
        except RuntimeError as exc:  # e.g. no viewer at the --connect address: the run itself is fine, say so
            print(f"vsredund: warning: the Rerun recording was not fully delivered: {exc}", file=sys.stderr)
        self.rec.disconnect()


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
