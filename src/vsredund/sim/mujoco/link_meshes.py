"""Triangle meshes of an arm's links, read from the compiled MuJoCo model, for 3-D views (Rerun).

One :class:`LinkMesh` per geom of the robot's bodies (the URDF links, named ``robot/<link>`` in MuJoCo):
mesh geoms give their compiled vertices and faces, box geoms (the Panda's fingers, the camera housing)
become 24-vertex boxes (4 per side, so per-vertex normals are the side normals). Other primitives are
skipped (the supported arms have none). Everything is in metres, in the geom frame; ``T_link_mesh`` is
the geom's pose in its body frame (``geom_pos``/``geom_quat``), which already includes the re-centring
and re-orientation MuJoCo applies to meshes when compiling. The body frames are the URDF link frames
(fixed links are not fused), i.e. Pinocchio's BODY frames of the same names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from vsredund.plant import LinkMesh
from vsredund.sim.mujoco.rotations import rotation_from_quat
from vsredund.sim.mujoco.scene import ROBOT_PREFIX
from vsredund.sim.mujoco.simulator import MujocoArm

if TYPE_CHECKING:
    from vsredund.robot.description import RobotDescription

__all__ = ["arm_link_meshes", "model_link_meshes"]


def _box(half: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A box of half-sizes ``half`` centred on the origin: 24 vertices (4 per side), 12 triangles."""
    vertices: list[NDArray[np.float64]] = []
    faces: list[tuple[int, int, int]] = []
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3  # (axis, u, v) right-handed: u × v = +axis
        for sign in (1.0, -1.0):
            base = len(vertices)
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[u], p[v] = sign * half[axis], a * half[u], b * half[v]
                vertices.append(p)
            quad = [(base, base + 1, base + 2), (base, base + 2, base + 3)]
            faces += quad if sign > 0 else [(i, k, j) for i, j, k in quad]  # outward normals on both sides
    return np.array(vertices), np.array(faces, dtype=np.int64)


def _pose(pos: NDArray[np.float64], quat: NDArray[np.float64]) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = rotation_from_quat(quat)
    T[:3, 3] = pos
    return T


def model_link_meshes(model: mujoco.MjModel, prefix: str = ROBOT_PREFIX) -> list[LinkMesh]:
    """The meshes of every geom on a body named ``prefix + link``, in geom order."""
    out = []
    for g in range(model.ngeom):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g])) or ""
        if not body.startswith(prefix):
            continue
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_MESH:
            m = int(model.geom_dataid[g])
            v0, nv = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
            f0, nf = int(model.mesh_faceadr[m]), int(model.mesh_facenum[m])
            vertices = model.mesh_vert[v0 : v0 + nv].astype(np.float64)
            faces = model.mesh_face[f0 : f0 + nf].astype(np.int64)  # indices local to the mesh
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            vertices, faces = _box(model.geom_size[g].astype(np.float64))
        else:
            continue
        r, gr, b = (round(255 * float(c)) for c in model.geom_rgba[g][:3])
        T = _pose(model.geom_pos[g], model.geom_quat[g])
        out.append(LinkMesh(body[len(prefix) :], vertices, faces, T, (r, gr, b)))
    return out


def arm_link_meshes(arm: MujocoArm | RobotDescription | str) -> list[LinkMesh]:
    """The link meshes of a MujocoArm, or of the arm of that description (a MujocoArm built and closed)."""
    if isinstance(arm, MujocoArm):
        return model_link_meshes(arm.model)
    with MujocoArm(arm) as sim:
        return model_link_meshes(sim.model)
