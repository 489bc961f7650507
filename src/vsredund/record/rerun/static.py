"""What a recording logs once: the scene (axes, target, pinhole, styles of the points and series) and the
robot's link meshes. The observer logs the per-iteration data (:mod:`vsredund.record.rerun.observer`)."""

from __future__ import annotations

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from vsredund.plant import LinkGeometry, PlantInfo
from vsredund.record.rerun.paths import (
    COLORS,
    CURRENT,
    DETECTED,
    ERROR,
    ERROR_NORM,
    FEATURES,
    GAIN,
    IMAGE,
    IMAGE_PLANE_DISTANCE_M,
    JOINT_POSITION,
    JOINT_VELOCITY,
    ROBOT,
    SWITCH_WEIGHT,
    TARGET,
    VELOCITY_MAIN,
    VELOCITY_SECONDARY,
    VELOCITY_TOTAL,
    WORLD,
)
from vsredund.trajectory import E_PREFIX, TWIST, indexed_columns
from vsredund.vision.camera import PinholeCamera

__all__ = ["log_robot_meshes", "log_scene"]


def log_scene(
    rec: rr.RecordingStream,
    info: PlantInfo,
    camera: PinholeCamera,
    colors: list[tuple[int, int, int]],
    feature_names: tuple[str, ...],
    *,
    is_arm: bool,
) -> None:
    """Everything static of a run: the world's axes, the target, the pinhole, the points' and series' styles."""
    up = rr.ViewCoordinates.RIGHT_HAND_Z_UP if is_arm else rr.ViewCoordinates.RIGHT_HAND_Y_DOWN
    rec.log(WORLD, up, static=True)
    if is_arm:  # the free camera's world is the target frame: no transform to draw
        T = info.T_world_target
        rec.log(TARGET, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
    corners = info.corners_target_m
    square = np.vstack([corners, corners[:1]])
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
    if colors:  # one colour per image point of the task: none for a task of other features
        rec.log(CURRENT, rr.Points2D.from_fields(colors=colors, radii=[3.0]), static=True)
    rec.log(DETECTED, rr.Points2D.from_fields(colors=[(255, 0, 255)], radii=[2.0]), static=True)

    rec.log(ERROR, rr.SeriesLines(names=indexed_columns(E_PREFIX, len(feature_names))), static=True)
    rec.log(FEATURES, rr.SeriesLines(names=list(feature_names)), static=True)
    rec.log(ERROR_NORM, rr.SeriesLines(names=["‖e‖"], colors=[(0, 0, 0)]), static=True)
    rec.log(SWITCH_WEIGHT, rr.SeriesLines(names=["λ̄"], colors=[(214, 39, 40)]), static=True)
    rec.log(GAIN, rr.SeriesLines(names=["λ"], colors=[(31, 119, 180)]), static=True)
    for path, prefix in ((VELOCITY_TOTAL, ""), (VELOCITY_MAIN, "main "), (VELOCITY_SECONDARY, "sec ")):
        rec.log(path, rr.SeriesLines(names=[prefix + c for c in TWIST], colors=list(COLORS)), static=True)
    if info.joints is not None:
        names = list(info.joints.names)
        rec.log(JOINT_POSITION, rr.SeriesLines(names=names), static=True)
        rec.log(JOINT_VELOCITY, rr.SeriesLines(names=[f"{j} q̇" for j in names]), static=True)


def log_robot_meshes(rec: rr.RecordingStream, links: LinkGeometry) -> tuple[list[str], list[str]]:
    """The links' meshes (static, under their link's transform); the link names and entity paths, in order."""
    names: list[str] = []
    paths: list[str] = []
    count: dict[str, int] = {}
    for mesh in links.meshes():
        link_path = f"{ROBOT}/{rr.escape_entity_path_part(mesh.link)}"
        if mesh.link not in count:
            count[mesh.link] = 0
            names.append(mesh.link)
            paths.append(link_path)
        path = f"{link_path}/mesh_{count[mesh.link]}"
        count[mesh.link] += 1
        T = mesh.T_link_mesh
        rec.log(path, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), static=True)
        vertices, faces = mesh.vertices.astype(np.float32), mesh.faces.astype(np.uint32)
        rec.log(
            path,
            rr.Mesh3D(
                vertex_positions=vertices,
                triangle_indices=faces,
                vertex_normals=_vertex_normals(vertices, faces),  # without normals Rerun draws meshes unlit
                albedo_factor=mesh.rgb,
            ),
            static=True,
        )
    return names, paths


def _vertex_normals(vertices: NDArray[np.float32], faces: NDArray[np.uint32]) -> NDArray[np.float32]:
    """Area-weighted unit vertex normals (smooth shading) of a triangle mesh; zero for unused vertices."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    face_normals = np.cross(b - a, c - a)  # length = 2 × area: larger triangles weigh more
    normals = np.zeros_like(vertices)
    for i in range(3):
        np.add.at(normals, faces[:, i], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
