"""The robot in Rerun's 3-D view: link meshes and Pinocchio link poses, recorded and read back."""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from vsredund.cli import main
from vsredund.config import load_scenario, scenarios_dir
from vsredund.record.files import read_trajectory_csv
from vsredund.robot.kinematics import ArmKinematics
from vsredund.sim.arm_plant import AnalyticFeatures, ArmPlant

rr = pytest.importorskip("rerun")
from rrd_helpers import read_rrd  # noqa: E402
from vsredund.record import rerun_log as rl  # noqa: E402
from vsredund.sim.link_meshes import arm_link_meshes  # noqa: E402
from vsredund.sim.mujoco_arm import ROBOT_PREFIX, MujocoArm, mujoco  # noqa: E402

ROBOTS = ["panda", "ur5"]
N_ITERATIONS = 20


def _plant(robot: str) -> ArmPlant:
    kin = ArmKinematics(robot)
    return ArmPlant(kin, kin.q_home, np.eye(4), AnalyticFeatures(np.zeros((4, 3))))  # kinematic: sim is None


@pytest.mark.parametrize("robot", ROBOTS)
def test_link_poses_and_meshes_equal_mujoco_bodies_and_geoms(robot: str) -> None:
    plant = _plant(robot)
    assert plant.sim is None
    meshes = plant.link_meshes()
    rng = np.random.default_rng(1)
    with MujocoArm(robot) as sim:
        m, d = sim.model, sim.data
        body = {name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, ROBOT_PREFIX + name) for name, *_ in meshes}
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in body.values() and m.geom_type[g] in (6, 7)]
        assert len(geoms) == len(meshes)  # every mesh and box geom of the robot, in geom order
        for _ in range(10):
            q = plant.kin.random_configuration(rng)
            sim.set_q(q)
            poses = plant.link_poses(q)
            assert set(poses) == set(body)  # the links that carry meshes
            for name, b in body.items():
                np.testing.assert_allclose(poses[name][:3, 3], d.xpos[b], rtol=0, atol=1e-9, err_msg=name)
                np.testing.assert_allclose(poses[name][:3, :3], d.xmat[b].reshape(3, 3), rtol=0, atol=1e-9)
            for g, (name, _, _, T_link_mesh, _) in zip(geoms, meshes, strict=True):
                T = poses[name] @ T_link_mesh  # the mesh as MuJoCo places it (after its compile re-centring)
                np.testing.assert_allclose(T[:3, 3], d.geom_xpos[g], rtol=0, atol=1e-9)
                np.testing.assert_allclose(T[:3, :3], d.geom_xmat[g].reshape(3, 3), rtol=0, atol=1e-9)


@pytest.mark.parametrize("robot", ROBOTS)
def test_meshes_have_sane_sizes_in_metres(robot: str) -> None:
    plant = _plant(robot)
    meshes = plant.link_meshes()
    poses = plant.link_poses(plant.kin.q_home)
    world = []
    for name, vertices, faces, T_link_mesh, rgb in meshes:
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
    plant = _plant("ur5")
    with MujocoArm("ur5") as sim:
        plant.sim = sim
        reused = [mesh[0] for mesh in plant.link_meshes()]
    assert reused == [mesh.link for mesh in arm_link_meshes("ur5")]


def test_link_poses_without_meshes_cover_every_link() -> None:
    plant = _plant("panda")
    poses = plant.link_poses(plant.kin.q_home)
    assert {"panda_link0", "panda_link7", "panda_hand", "panda_leftfinger"} <= set(poses)
    np.testing.assert_allclose(poses["panda_link0"], np.eye(4), atol=1e-12)


# --- recordings --------------------------------------------------------------------------------------


def _short(tmp_path: Path, name: str, iterations: int, features: str) -> Path:
    """A copy of scenario `name` stopping after `iterations`, with [vision] features set (whatever its default)."""
    text = (scenarios_dir() / f"{name}.toml").read_text()
    text, count = re.subn(r"(?m)^max_iterations\s*=\s*\d+", f"max_iterations = {iterations}", text)
    assert count == 1
    line = f'features = "{features}"'
    text, count = re.subn(r"(?m)^features\s*=.*$", line, text)
    if not count:
        text, count = re.subn(r"(?m)^\[vision\][^\n]*$", f"[vision]\n{line}", text)
    if not count:
        text += f"\n[vision]\n{line}\n"
    path = tmp_path / f"{name}-short.toml"
    path.write_text(text)
    return path


def _column(chunks: list, component: str) -> tuple[np.ndarray, np.ndarray]:
    """`iteration` index and the component's rows (one value each) of one entity, sorted by iteration."""
    iterations, values = [], []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if component in batch.schema.names:
            iterations += batch.column("iteration").to_pylist()
            values += [row[0] for row in batch.column(component).to_pylist()]
    order = np.argsort(iterations, kind="stable")
    return np.asarray(iterations)[order], np.asarray(values, dtype=np.float64)[order]


def _poses(chunks: list) -> tuple[np.ndarray, np.ndarray]:
    """`iteration` index and T (k×4×4) from the Transform3D rows of one entity."""
    k, t = _column(chunks, "Transform3D:translation")
    k2, mat = _column(chunks, "Transform3D:mat3x3")
    np.testing.assert_array_equal(k, k2)
    T = np.tile(np.eye(4), (len(k), 1, 1))
    T[:, :3, :3] = mat.reshape(-1, 3, 3).transpose(0, 2, 1)  # stored column-major
    T[:, :3, 3] = t
    return k, T


def _record(tmp_path: Path, name: str, iterations: int, features: str) -> tuple[Path, Path, Path]:
    scenario = _short(tmp_path, name, iterations, features)
    rrd, out = tmp_path / f"{name}.rrd", tmp_path / "out"
    assert main(["run", str(scenario), "--rerun", str(rrd), "--out", str(out)]) in (0, 1)
    return scenario, rrd, out / "trajectory.csv"


def _check_robot(
    rrd: Path, header: list[str], data: np.ndarray, robot: str
) -> tuple[dict[str, list], ArmKinematics, np.ndarray]:
    """Meshes static, one link transform per iteration equal to Pinocchio's at the recorded q; T_world_cam."""
    temporal, static = read_rrd(rrd)
    n_rows = data.shape[0]
    kin = ArmKinematics(robot)
    qs = data[:, header.index("q_1") : header.index("q_1") + kin.n]
    plant = ArmPlant(kin, kin.q_home, np.eye(4), AnalyticFeatures(np.zeros((4, 3))))
    meshes = plant.link_meshes()
    per_link: dict[str, int] = defaultdict(int)
    for name, *_ in meshes:
        per_link[name] += 1
    for name, count in per_link.items():
        link = f"/{rl.ROBOT}/{rr.escape_entity_path_part(name)}"
        for i in range(count):
            assert f"{link}/mesh_{i}" in static, (link, i)
        assert f"{link}/mesh_{count}" not in static
        k, T = _poses(temporal[link])
        np.testing.assert_array_equal(k, np.arange(n_rows), err_msg=link)  # one transform per iteration
        expected = np.array([plant.link_poses(q)[name] for q in qs])
        np.testing.assert_allclose(T, expected, rtol=0, atol=2e-6, err_msg=link)  # float32 in the file
    k, T_cam = _poses(temporal["/" + rl.CAMERA])
    np.testing.assert_array_equal(k, np.arange(n_rows))
    np.testing.assert_allclose(T_cam, np.array([kin.camera_pose(q) for q in qs]), rtol=0, atol=2e-6)
    return temporal, kin, qs


def test_kinematic_arm_recording_has_the_robot(tmp_path: Path) -> None:
    scenario, rrd, csv = _record(tmp_path, "panda-case2b", N_ITERATIONS, "analytic")
    s = load_scenario(scenario)
    assert s.plant == "panda" and s.features == "analytic" and s.robot.mode == "kinematic"
    _, kin, qs = _check_robot(rrd, *read_trajectory_csv(csv), "panda")
    assert qs.shape == (N_ITERATIONS, kin.n)
    assert np.ptp(qs, axis=0).max() > 1e-3  # the arm moved: poses differ from one iteration to the next


@pytest.mark.parametrize("link_interval_s", [0.0, 3600.0])
def test_link_transforms_survive_small_and_time_based_flushes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, link_interval_s: float
) -> None:
    from vsredund.build import build_loop

    monkeypatch.setattr(rl, "LINK_FLUSH_INTERVAL_S", link_interval_s)
    scenario = load_scenario(_short(tmp_path, "panda-case2b", N_ITERATIONS, "analytic"))
    loop = build_loop(scenario)
    rrd = tmp_path / "small.rrd"
    loop.observer = rl.RerunObserver.for_run(scenario, loop, rrd_path=rrd, flush_rows=3, flush_interval_s=0.0)
    traj = loop.run()
    _check_robot(rrd, traj.columns, traj.data, "panda")


def test_rendered_arm_recording_has_the_robot_and_the_images(tmp_path: Path) -> None:
    iterations = 5
    scenario, rrd, csv = _record(tmp_path, "panda-case2b", iterations, "rendered")
    assert load_scenario(scenario).features == "rendered"
    temporal, _, _ = _check_robot(rrd, *read_trajectory_csv(csv), load_scenario(scenario).plant)
    k = [i for chunk in temporal["/" + rl.IMAGE] for i in chunk.to_record_batch().column("iteration").to_pylist()]
    assert sorted(k) == list(range(iterations))  # one wrist image per iteration
