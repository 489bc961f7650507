"""Rerun recording of a servo run: :class:`RerunObserver` streams every iteration (see
:meth:`RerunObserver.for_run`), laid out by :func:`default_blueprint` like the paper's Fig. 2/3.

Modules: :mod:`~vsredund.record.rerun.paths` (the entity paths, stable, with what each holds),
:mod:`~vsredund.record.rerun.blueprint`, :mod:`~vsredund.record.rerun.sinks` (an ``.rrd`` file, a spawned
viewer, a running viewer at an address), :mod:`~vsredund.record.rerun.columns` (Arrow columns from numpy)
and :mod:`~vsredund.record.rerun.observer`.

Timelines: ``iteration`` (sequence, k) and ``time`` (duration, k·dt seconds). The scalar values are the
trajectory's columns, unchanged (float64), so they equal trajectory.csv.

Image coordinates. Everything 2-D is in pixels of the camera's pinhole model: the plant's camera
(``PlantInfo.camera``) where it has one, else the scenario's ``[camera] fovy/width/height``. The free camera
has no image: its normalised features are drawn through that same *virtual* pinhole (u = f·x + cx,
v = f·y + cy, defaults 60°, 320×240), so image view and 3-D frustum agree and the layout is the same for
every plant.

What the observer reads (the typed contract of :mod:`vsredund.plant` and :mod:`vsredund.servo`, nothing
else of the plant or the loop):

* once, ``on_start(info, columns)``: ``info.corners_target_m`` (the target square), ``info.camera``
  (intrinsics, when the plant has a camera), ``info.T_world_target`` (drawn for arms; the free camera's world
  is the target frame), ``info.joints`` (names and limits: the joint plots), ``info.links`` (``meshes()``
  once, logged static) and the trajectory's column names (each value is found by column name);
* per iteration, ``on_iteration(it, row)``: the row (scalars, twists, e, s, q, q̇), and from
  ``it.measurement`` the camera pose of that measurement (``T_world_cam``, or ``T_cam_target⁻¹`` for the
  free camera), ``info.links.poses(q)`` at the measured q, the wrist image and the detected corners; the
  desired features s* = s − e of the first iteration;
* at the end, ``on_finish(trajectory)``: the outcome and events.

Overhead. Each iteration only copies the trajectory row and the poses into a buffer (and, on rendered
runs, encodes the JPEG image). Scalars, transforms, points, images and the trajectory blocks (built with
numpy indexing into ready Arrow arrays) go out with ``send_columns`` every ``flush_interval_s`` of wall time
(0.1 s) or ``flush_rows`` rows, and at the end (the robot's link transforms every ``link_flush_interval_s``,
0.5 s: one chunk per link each time): a live viewer lags by at most that. Measured: about +20 µs per
free-camera iteration plus ~15 ms per run (set-up, closing the file); a rendered Panda loop +5 to +22 % at
320×240 and 640×480 (JPEG encoding, and Rerun's writer threads sharing the two cores with the software
rasteriser: the figure varies with the load). The Panda's links add ~30 µs per kinematic iteration, ~0.1 ms
per rendered one, ~1 kB per iteration and ~64 kB of meshes once.
"""

from vsredund.record.rerun.blueprint import default_blueprint
from vsredund.record.rerun.observer import RerunObserver
from vsredund.record.rerun.sinks import grpc_url, open_stream

__all__ = ["RerunObserver", "default_blueprint", "grpc_url", "open_stream"]
