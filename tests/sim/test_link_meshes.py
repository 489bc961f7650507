"""Link meshes (from the MuJoCo model) and link poses (from Pinocchio) of the arms, for 3-D views: the two
place every mesh where MuJoCo does, in metres, and reuse the plant's simulator when it has one."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vsredund.robot.kinematics import ArmKinematics
from vsredund.sim.arm_plant import ArmLinks
from vsredund.sim.mujoco import ROBOT_PREFIX, MujocoArm
from vsredund.sim.mujoco.link_meshes import arm_link_meshes

ROBOTS = ["panda", "ur5"]


def _links(robot: str, sim: MujocoArm | None = None) -> ArmLinks:
    return ArmLinks(ArmKinematics(robot), sim)  # without a simulator: meshes from a model built for the purpose


@pytest.mark.parametrize("robot", ROBOTS)
def test_link_poses_and_meshes_equal_mujoco_bodies_and_geoms(robot: str) -> None:
    links = _links(robot)
    meshes = links.meshes()
    rng = np.random.default_rng(1)
    with MujocoArm(robot) as sim:
        m, d = sim.model, sim.data
        body = {mesh.link: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, ROBOT_PREFIX + mesh.link) for mesh in meshes}
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in body.values() and m.geom_type[g] in (6, 7)]
        assert len(geoms) == len(meshes)  # every mesh and box geom of the robot, in geom order
        for _ in range(10):
            q = links.kin.random_configuration(rng)
            sim.set_q(q)
            poses = links.poses(q)
            assert set(poses) == set(body)  # the links that carry meshes
            for name, b in body.items():
                np.testing.assert_allclose(poses[name][:3, 3], d.xpos[b], rtol=0, atol=1e-9, err_msg=name)
                np.testing.assert_allclose(poses[name][:3, :3], d.xmat[b].reshape(3, 3), rtol=0, atol=1e-9)
            for g, mesh in zip(geoms, meshes, strict=True):
                T = poses[mesh.link] @ mesh.T_link_mesh  # the mesh as MuJoCo places it (after its compile re-centring)
                np.testing.assert_allclose(T[:3, 3], d.geom_xpos[g], rtol=0, atol=1e-9)
                np.testing.assert_allclose(T[:3, :3], d.geom_xmat[g].reshape(3, 3), rtol=0, atol=1e-9)


@pytest.mark.parametrize("robot", ROBOTS)
def test_meshes_have_sane_sizes_in_metres(robot: str) -> None:
    links = _links(robot)
    meshes = links.meshes()
    poses = links.poses(links.kin.q_home)
    world = []
    for mesh in meshes:
        name, vertices, faces, T_link_mesh, rgb = mesh.link, mesh.vertices, mesh.faces, mesh.T_link_mesh, mesh.rgb
        assert vertices.ndim == 2 and vertices.shape[1] == 3 and faces.shape[1] == 3
        assert faces.min() >= 0 and faces.max() < len(vertices)
        extent = np.ptp(vertices, axis=0).max()
        assert 0.005 < extent < 0.7, (name, extent)  # metres, not millimetres (UR5 upper arm: 0.54)
        assert len(rgb) == 3 and all(0 <= c <= 255 for c in rgb)
        T = poses[name] @ T_link_mesh
        world.append(vertices @ T[:3, :3].T + T[:3, 3])
    points = np.vstack(world)
    size = np.ptp(points, axis=0)
    assert 0.5 < size.max() < 1.5, size  # the whole arm at home: about a metre
    assert points[:, 2].min() > -0.05  # standing on the floor


def test_link_meshes_reuse_the_plant_simulator() -> None:
    with MujocoArm("ur5") as sim:
        reused = [mesh.link for mesh in _links("ur5", sim).meshes()]
    assert reused == [mesh.link for mesh in arm_link_meshes("ur5")]


def test_link_poses_without_meshes_cover_every_link() -> None:
    links = _links("panda")
    poses = links.poses(links.kin.q_home)
    assert {"panda_link0", "panda_link7", "panda_hand", "panda_leftfinger"} <= set(poses)
    np.testing.assert_allclose(poses["panda_link0"], np.eye(4), atol=1e-12)
