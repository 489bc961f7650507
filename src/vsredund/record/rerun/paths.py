"""Entity paths of a vsredund recording, and the constants of what is drawn there.

The paths are stable (tests and users' blueprints name them); ``<b>`` is a 4-digit block index, ``<link>``
the plant's link name escaped::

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
    world/robot/<link>                     Transform3D T_world_link (arms with link geometry)
    world/robot/<link>/mesh_<i>            Transform3D T_link_mesh + Mesh3D (static)
    plots/error                            Scalars (2N series e_1…), e = s − s* (normalised coordinates)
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
"""

from __future__ import annotations

__all__ = [
    "APPLICATION_ID",
    "CAMERA",
    "CAMERA_PATH",
    "COLORS",
    "CURRENT",
    "DESIRED",
    "DETECTED",
    "ERROR",
    "ERROR_NORM",
    "EVENTS",
    "FEATURES",
    "GAIN",
    "IMAGE",
    "IMAGE_PLANE_DISTANCE_M",
    "IMAGE_TRAJECTORY",
    "JOINT_POSITION",
    "JOINT_VELOCITY",
    "JPEG_QUALITY",
    "LINK_FLUSH_INTERVAL_S",
    "ROBOT",
    "SCENARIO_INFO",
    "SWITCH_WEIGHT",
    "TARGET",
    "TRAJECTORY_BLOCK",
    "VELOCITY_MAIN",
    "VELOCITY_SECONDARY",
    "VELOCITY_TOTAL",
    "WORLD",
]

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
FEATURES = "plots/features"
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
COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75))
