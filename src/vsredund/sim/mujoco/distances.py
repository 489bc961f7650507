"""Robot–obstacle distances from MuJoCo's geometry: the measurement the obstacle-avoidance task needs.

For each (robot geom, obstacle) pair, ``mj_geomDistance`` gives the signed distance and the segment
between the two nearest points (convex hulls for the link meshes, exact primitives for the obstacles); a
pair farther than ``distmax_m`` is reported at distmax_m, which bounds the cost of a far pair to its
bounding-sphere test. Robot geoms are those of the bodies under ROBOT_PREFIX, the camera housing included.
Moving obstacles (a velocity) are mocap bodies placed at p(t) = p(0) + v·t before each query.
Plain arrays out; the point Jacobians are the caller's (Pinocchio's, the controller's kinematics).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from vsredund.errors import ModelError
from vsredund.sim.mujoco.scene import OBSTACLE_BODY, OBSTACLE_GEOM, ROBOT_PREFIX
from vsredund.sim.mujoco.simulator import MujocoArm

__all__ = ["DEFAULT_DISTMAX_M", "ObstacleDistances", "PairDistances"]

DEFAULT_DISTMAX_M = 1.0  # beyond this a pair is "far": reported at 1 m, and min_obstacle_distance saturates


@dataclass(frozen=True)
class PairDistances:
    """One query: pair i is robot geom ``links[i]`` (URDF link name) against obstacle ``obstacle[i]``."""

    links: tuple[str, ...]
    obstacle: NDArray[np.int64]  # index into the scene's obstacles
    distance_m: NDArray[np.float64]  # signed: ≤ 0 touching or penetrating
    point_robot_world: NDArray[np.float64]  # m×3 nearest point on the robot geom [m]
    point_obstacle_world: NDArray[np.float64]  # m×3 nearest point on the obstacle [m]
    velocity_obstacle_world: NDArray[np.float64]  # m×3 the obstacle's velocity [m/s]


class ObstacleDistances:
    """Distance queries between the arm of a :class:`MujocoArm` and the obstacles of its scene."""

    def __init__(self, sim: MujocoArm, *, distmax_m: float = DEFAULT_DISTMAX_M) -> None:
        if not distmax_m > 0:
            raise ValueError(f"distmax_m must be > 0, got {distmax_m!r}")
        self.sim = sim
        self.distmax_m = float(distmax_m)
        m = sim.model
        self._robot_geoms: list[tuple[int, str]] = []
        for g in range(m.ngeom):
            body = m.body(int(m.geom_bodyid[g])).name
            if body.startswith(ROBOT_PREFIX):
                self._robot_geoms.append((g, body.removeprefix(ROBOT_PREFIX)))
        self._obstacles: list[tuple[int, int]] = []  # (geom id, mocap id)
        for i in range(len(sim.obstacles)):
            geom = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, OBSTACLE_GEOM.format(i)))
            body = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, OBSTACLE_BODY.format(i)))
            if geom < 0 or body < 0:
                raise ModelError(f"{sim.description.name}: obstacle #{i} is missing from the compiled scene")
            self._obstacles.append((geom, int(m.body_mocapid[body])))
        self._p0 = np.array([np.asarray(o.T_world_obstacle)[:3, 3] for o in sim.obstacles]).reshape(-1, 3)
        self._v = np.array([o.velocity_world_m_s for o in sim.obstacles], dtype=np.float64).reshape(-1, 3)
        self._fromto = np.zeros(6)

    @property
    def n_obstacles(self) -> int:
        return len(self._obstacles)

    def query(self, q: NDArray[np.float64], time_s: float) -> PairDistances:
        """Every (robot geom, obstacle) pair at joint positions q [rad] and time ``time_s`` [s]."""
        sim, m, d = self.sim, self.sim.model, self.sim.data
        d.qpos[: sim.n] = q
        for k, (_, mocap) in enumerate(self._obstacles):
            d.mocap_pos[mocap] = self._p0[k] + self._v[k] * time_s
        mujoco.mj_kinematics(m, d)  # positions only: velocities and the physics state are untouched
        links, obstacle, dist, p_r, p_o = [], [], [], [], []
        fromto = self._fromto
        for k, (geom_o, _) in enumerate(self._obstacles):
            for geom_r, link in self._robot_geoms:
                fromto[:] = 0.0
                dist.append(mujoco.mj_geomDistance(m, d, geom_r, geom_o, self.distmax_m, fromto))
                links.append(link)
                obstacle.append(k)
                p_r.append(fromto[:3].copy())
                p_o.append(fromto[3:].copy())
        idx = np.array(obstacle, dtype=np.int64)
        return PairDistances(
            links=tuple(links),
            obstacle=idx,
            distance_m=np.array(dist, dtype=np.float64),
            point_robot_world=np.array(p_r).reshape(-1, 3),
            point_obstacle_world=np.array(p_o).reshape(-1, 3),
            velocity_obstacle_world=self._v[idx] if idx.size else np.zeros((0, 3)),
        )
