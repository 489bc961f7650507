"""The arm against its own world: a link or the camera below the floor, into the target board, or into itself.

One query is MuJoCo's own collision pipeline (``mj_kinematics`` + ``mj_collision``, broad phase then the
convex hulls of the link meshes) on an MjData of its own, so the simulator's physics state is never touched.
A contact (signed distance ≤ 0) is kept when it is one of:

- a robot geom and the floor plane (MuJoCo's plane is a half-space: a link wholly below it is in contact);
- a robot geom and the target board (its plate or its square);
- two robot geoms whose bodies are not joined by a joint (self-collision).

Excluded, and why. The base link rests on the floor by construction (its underside at z = 0), so it and every
link welded to it (no joint in between: MuJoCo's ``body_weldid`` is the world's) are never checked against
the floor — they cannot move, so a contact there is the mounting, not a fault; MuJoCo's same-weld filter
drops those pairs anyway. Links joined by a joint always overlap at the joint (the URDF's collision meshes
do), so such pairs are excluded from self-collision, as MuJoCo's parent filter does; the filter is applied
here on weld bodies so that it also covers the first moving link against the base welded to the world, which
MuJoCo's own filter leaves in. Obstacles (``[[obstacles]]``) are :mod:`vsredund.sim.mujoco.distances`'
business and the occluder collides with nothing: both are ignored here.

Cost (`vsredund.bench.bench_collision_check`, 2-core machine under load): 5.6 µs a query on the UR5, 6.0 µs
on the Panda over the configurations of their case-2b runs (no contact, the usual case: the broad phase
rejects every pair), so every geom of the arm is checked at every iteration, the camera housing included.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from vsredund.sim.mujoco.scene import ROBOT_PREFIX, TARGET_PLATE, TARGET_SQUARE
from vsredund.sim.mujoco.simulator import MujocoArm

__all__ = ["FLOOR_GEOM", "SceneCollisions"]

FLOOR_GEOM = "floor"  # of models/<name>/scene.xml
_CAMERA_HOUSING = "camera_housing"  # the wrist camera's body (scene.py): reported as "the camera"

# what a geom is to this check
_OTHER, _ROBOT, _FLOOR, _BOARD = 0, 1, 2, 3


class SceneCollisions:
    """Floor, target-board and self-collision queries for the arm of a :class:`MujocoArm`."""

    def __init__(self, sim: MujocoArm) -> None:
        self.sim = sim
        m = sim.model
        self._data = mujoco.MjData(m)  # its own: queries never disturb the simulator's state or contacts
        kind = np.full(m.ngeom, _OTHER, dtype=np.int64)
        names: list[str] = []
        weld_world = 0  # MuJoCo's world body
        for g in range(m.ngeom):
            geom, body = m.geom(g).name, int(m.geom_bodyid[g])
            body_name = m.body(body).name
            if body_name.startswith(ROBOT_PREFIX):
                kind[g] = _ROBOT
                link = body_name.removeprefix(ROBOT_PREFIX)
                names.append("the camera" if geom == _CAMERA_HOUSING else f"link {link}")
            else:
                if geom == FLOOR_GEOM:
                    kind[g] = _FLOOR
                elif geom in (TARGET_PLATE, TARGET_SQUARE):
                    kind[g] = _BOARD
                names.append(geom)
        self._kind = kind
        self._names = names
        weld = m.body_weldid
        self._weld = weld[m.geom_bodyid]  # weld body of each geom
        # weld body of the parent of each geom's weld body: joined by one joint when it is the other's weld body
        self._weld_parent = weld[m.body_parentid[weld[m.geom_bodyid]]]
        self._on_base = self._weld == weld_world  # robot geoms that cannot move: the base and links welded to it

    def first_contact(self, q: NDArray[np.float64]) -> str | None:
        """The deepest forbidden contact at joint positions q [rad], as "what and what (penetration … mm)",
        or None when the arm is clear of the floor, the board and itself."""
        sim, m, d = self.sim, self.sim.model, self._data
        d.qpos[: sim.n] = q
        d.mocap_pos[:] = sim.data.mocap_pos  # the target board where the simulator has put it
        d.mocap_quat[:] = sim.data.mocap_quat
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        if d.ncon == 0:  # the usual case: reading d.contact (a view of the whole contact buffer) costs 0.1 ms
            return None
        contact = d.contact
        geoms, dists = contact.geom[: d.ncon], contact.dist[: d.ncon]
        worst: tuple[float, str] | None = None
        for (g1, g2), dist in zip(geoms, dists, strict=True):
            what = self._forbidden(int(g1), int(g2))
            if what is not None and (worst is None or dist < worst[0]):
                worst = (float(dist), what)
        if worst is None:
            return None
        return f"{worst[1]} (penetration {-1000.0 * worst[0]:.1f} mm)"

    def _forbidden(self, g1: int, g2: int) -> str | None:
        kind, names = self._kind, self._names
        k1, k2 = int(kind[g1]), int(kind[g2])
        if k1 != _ROBOT:
            if k2 != _ROBOT:
                return None
            g1, g2, k1, k2 = g2, g1, k2, k1
        if k2 == _FLOOR:
            return None if self._on_base[g1] else f"{names[g1]} below the floor"
        if k2 == _BOARD:
            return f"{names[g1]} hits the target board"
        if k2 == _ROBOT:
            w1, w2 = self._weld[g1], self._weld[g2]
            if w1 == w2 or self._weld_parent[g1] == w2 or self._weld_parent[g2] == w1:
                return None  # one rigid body, or joined by a joint: they overlap at the joint by construction
            return f"self-collision: {names[g1]} and {names[g2]}"
        return None
