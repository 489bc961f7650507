"""Robots as data: `plant` names a bundled robot folder or a folder of the user's own, and nothing else changes.

A folder copied out of the package must run exactly like the bundled robot it copies (same URDF, same
numbers: the same trajectory, bit for bit), including a folder that carries its own URDF and meshes.
"""

from __future__ import annotations

import pickle
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import vsredund
from vsredund.config import ConfigError, PlantRef, Scenario, load_scenario, resolve_scenario
from vsredund.errors import ScenarioError
from vsredund.resources import models_dir
from vsredund.robot.description import load_description
from vsredund.robot.paths import URDF_PACKAGE_PREFIX, example_robot_data_dir

ITERATIONS = 40  # enough rows to compare two runs, a fraction of a second per run


def _scenario_text(bundled: str, plant: str) -> str:
    """The bundled scenario's file with its `plant` line replaced."""
    text = resolve_scenario(bundled).read_text()
    text, count = re.subn(r'^plant = "[^"]*"', f'plant = "{plant}"', text, count=1, flags=re.M)
    assert count == 1
    return text


def _short_run(scenario: Scenario) -> np.ndarray:
    return vsredund.run(scenario.with_(max_iterations=ITERATIONS)).trajectory.data


def test_a_robot_folder_copied_outside_the_package_runs_like_the_bundled_one(tmp_path, monkeypatch):
    cell = tmp_path / "cell"
    shutil.copytree(models_dir() / "ur5", cell / "my-ur5")
    (cell / "case.toml").write_text(_scenario_text("ur5-jointlimit-large", "./my-ur5"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the folder is relative to the scenario file, not to the working directory

    mine = load_scenario(cell / "case.toml")
    assert mine.plant.is_arm and mine.plant.robot_toml == cell / "my-ur5" / "robot.toml"
    assert mine.plant == str(cell / "my-ur5")  # a folder is named by its absolute path
    bundled = vsredund.load("ur5-jointlimit-large")
    np.testing.assert_array_equal(_short_run(mine), _short_run(bundled))


def test_a_robot_folder_beside_a_scenario_opened_by_a_bare_relative_name(tmp_path, monkeypatch):
    """`vsredund run case.toml` from the file's own folder with plant = "./my-ur5": the folder, not a name."""
    shutil.copytree(models_dir() / "ur5", tmp_path / "my-ur5")
    (tmp_path / "case.toml").write_text(_scenario_text("ur5-jointlimit-large", "./my-ur5"))
    monkeypatch.chdir(tmp_path)
    assert load_scenario("case.toml").plant.robot_toml == tmp_path / "my-ur5" / "robot.toml"
    proc = subprocess.run(
        [sys.executable, "-m", "vsredund", "run", "case.toml", "--out", "out"], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr


def test_a_robot_folder_with_its_own_urdf_and_meshes(tmp_path):
    """The xArm 7 moved into a folder of its own: URDF beside robot.toml, meshes relative to the URDF."""
    folder = tmp_path / "robots" / "my-xarm"
    shutil.copytree(models_dir() / "xarm7", folder)
    urdf_in_erd = example_robot_data_dir() / load_description("xarm7").urdf_path.relative_to(example_robot_data_dir())
    text = urdf_in_erd.read_text()
    meshes = sorted(set(re.findall(re.escape(URDF_PACKAGE_PREFIX) + r"([^\"]+)", text)))
    assert meshes, "the xArm's URDF names its meshes by package:// paths"
    for mesh in meshes:
        (folder / "meshes").mkdir(exist_ok=True)
        shutil.copy(example_robot_data_dir() / mesh, folder / "meshes" / Path(mesh).name)
        text = text.replace(URDF_PACKAGE_PREFIX + mesh, f"meshes/{Path(mesh).name}")
    assert URDF_PACKAGE_PREFIX not in text
    (folder / "arm.urdf").write_text(text)
    toml = (
        (folder / "robot.toml")
        .read_text()
        .replace('urdf = "robots/xarm_description/urdf/xarm7.urdf"', 'urdf = "arm.urdf"')
    )
    (folder / "robot.toml").write_text(toml)
    (tmp_path / "case.toml").write_text(_scenario_text("xarm7-case2b", "robots/my-xarm"))

    mine = load_scenario(tmp_path / "case.toml")
    assert load_description(mine.plant.robot).urdf_path == folder / "arm.urdf"
    np.testing.assert_array_equal(_short_run(mine), _short_run(vsredund.load("xarm7-case2b")))


def test_a_bundled_name_is_never_shadowed_by_a_folder(tmp_path, monkeypatch):
    (tmp_path / "ur5").mkdir()
    (tmp_path / "ur5" / "robot.toml").write_text("not a robot")
    monkeypatch.chdir(tmp_path)
    assert vsredund.load("ur5-jointlimit-large").plant.robot_toml == models_dir() / "ur5" / "robot.toml"
    assert Scenario.from_mapping(
        {"name": "x", "plant": "ur5", "camera": {"start": [0, 0, 0.5, 0, 0, 0], "goal": [0, 0, 0.3, 0, 0, 0]}}
    ).plant.robot_toml == (models_dir() / "ur5" / "robot.toml")


@pytest.mark.parametrize(
    ("plant", "message"),
    [
        (
            "kuka",
            r"plant = 'kuka' is not 'free-camera' nor a bundled robot \(panda, ur5, xarm7\); a robot folder "
            r"of your own is written as a path, e\.g\. plant = '\./kuka'",
        ),
        # resolved against the scenario file's folder, which the message then shows
        ("./nowhere", r"plant = '/.*/nowhere' is not a robot folder: /.*/nowhere/robot\.toml does not exist"),
        ("", r"plant must be a string \('free-camera', a robot name or a robot folder\), got ''"),
    ],
)
def test_a_plant_that_is_no_robot_is_refused_by_name(tmp_path, plant, message):
    path = tmp_path / "case.toml"
    path.write_text(_scenario_text("ur5-jointlimit-large", plant))
    with pytest.raises(ScenarioError, match=f"^{re.escape(str(path))}: {message}"):
        load_scenario(path)
    proc = subprocess.run(
        [sys.executable, "-m", "vsredund", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert re.search(message, proc.stderr) and not (tmp_path / "out").exists()


def test_a_plant_keeps_its_folder_through_pickling_and_the_config_round_trip(tmp_path):
    shutil.copytree(models_dir() / "panda", tmp_path / "arm")
    plant = PlantRef(str(tmp_path / "arm"), tmp_path / "arm" / "robot.toml")
    back = pickle.loads(pickle.dumps(plant))  # sweep and check workers receive scenarios pickled
    assert type(back) is PlantRef and back == plant and back.robot_toml == plant.robot_toml and back.is_arm
    assert not PlantRef("free-camera").is_arm
    with pytest.raises(ValueError, match="the free camera has no robot description"):
        _ = PlantRef("free-camera").robot
    scenario = load_scenario(resolve_scenario("panda-case3e-analytic")).with_(plant=str(tmp_path / "arm"))
    assert scenario.plant.robot_toml == tmp_path / "arm" / "robot.toml"
    assert tomllib.loads(f'plant = "{scenario.to_mapping()["plant"]}"')["plant"] == str(tmp_path / "arm")
    with pytest.raises(ConfigError, match="not a robot folder"):
        scenario.with_(plant=str(tmp_path / "missing"))
