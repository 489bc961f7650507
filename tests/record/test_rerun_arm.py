"""The robot in Rerun's 3-D view: link meshes and Pinocchio link poses, recorded and read back."""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rrd_helpers import read_rrd

from vsredund.cli import main
from vsredund.config import load_scenario, scenarios_dir
from vsredund.record.files import read_trajectory_csv
from vsredund.record.rerun import RerunObserver
from vsredund.record.rerun import paths as rl
from vsredund.robot.kinematics import ArmKinematics
from vsredund.sim.arm_plant import ArmLinks

N_ITERATIONS = 20  # the meshes and link poses themselves are checked in tests/sim/test_link_meshes.py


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
    links = ArmLinks(kin, None)
    per_link: dict[str, int] = defaultdict(int)
    for mesh in links.meshes():
        per_link[mesh.link] += 1
    for name, count in per_link.items():
        link = f"/{rl.ROBOT}/{rr.escape_entity_path_part(name)}"
        for i in range(count):
            assert f"{link}/mesh_{i}" in static, (link, i)
        assert f"{link}/mesh_{count}" not in static
        k, T = _poses(temporal[link])
        np.testing.assert_array_equal(k, np.arange(n_rows), err_msg=link)  # one transform per iteration
        expected = np.array([links.poses(q)[name] for q in qs])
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
def test_link_transforms_survive_small_and_time_based_flushes(tmp_path: Path, link_interval_s: float) -> None:
    import vsredund

    scenario = load_scenario(_short(tmp_path, "panda-case2b", N_ITERATIONS, "analytic"))
    rrd = tmp_path / "small.rrd"
    observer = RerunObserver.for_run(
        scenario, rrd_path=rrd, flush_rows=3, flush_interval_s=0.0, link_flush_interval_s=link_interval_s
    )
    traj = vsredund.run(scenario, observers=[observer]).trajectory
    _check_robot(rrd, traj.columns, traj.data, "panda")


def test_rendered_arm_recording_has_the_robot_and_the_images(tmp_path: Path) -> None:
    iterations = 5
    scenario, rrd, csv = _record(tmp_path, "panda-case2b", iterations, "rendered")
    assert load_scenario(scenario).features == "rendered"
    temporal, _, _ = _check_robot(rrd, *read_trajectory_csv(csv), load_scenario(scenario).plant)
    k = [i for chunk in temporal["/" + rl.IMAGE] for i in chunk.to_record_batch().column("iteration").to_pylist()]
    assert sorted(k) == list(range(iterations))  # one wrist image per iteration
