"""Deterministic plants give bit-identical runs: the same trajectory array (np.array_equal, not allclose) and
the same metrics, on a re-run in the same process and in a fresh interpreter. This is what lets the golden
files (tests/golden/) use tight tolerances for free-camera and kinematic/dynamic arm scenarios; rendered
runs are not covered (see tests/golden/README.md for what may vary there)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.config import load_scenario, scenario_paths
from vsredund.metrics import compute_metrics

FRESH_RUN = """
import json, sys
import numpy as np
from vsredund.build import build_loop
from vsredund.metrics import compute_metrics
from vsredund.config import load_scenario
from pathlib import Path
traj = build_loop(load_scenario(Path(sys.argv[1]))).run()
np.save(sys.argv[2], traj.data)
print(json.dumps(compute_metrics(traj), default=float))
"""


def _path(name: str):
    paths = scenario_paths()
    # a renamed scenario must fail here, not skip: the determinism claim would silently lose its subject
    assert name in paths, f"scenario {name} is not bundled (vsredund/data/scenarios/{name}.toml): rename it here"
    return paths[name]


def _run(name: str):
    traj = build_loop(load_scenario(_path(name))).run()
    return traj, compute_metrics(traj)


def _same_metrics(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y or type(x) is not type(y):
            return False
    return True


def _assert_identical_reruns(name: str) -> None:
    (t1, m1), (t2, m2) = _run(name), _run(name)
    assert len(t1) > 1
    assert t1.columns == t2.columns
    assert np.array_equal(t1.data, t2.data), f"{name}: trajectories differ on re-run"
    assert _same_metrics(m1, m2), f"{name}: metrics differ on re-run: {m1} vs {m2}"


@pytest.mark.parametrize("name", ["paper-case2b", "paper-case3e"])
def test_free_camera_reruns_are_bit_identical(name):
    _assert_identical_reruns(name)


def test_free_camera_run_in_a_fresh_interpreter_is_bit_identical(tmp_path):
    name = "paper-case3e"  # P_lambda, beta schedule, a full 6-dof secondary twist
    traj, metrics = _run(name)
    npy = tmp_path / "data.npy"
    result = subprocess.run(
        [sys.executable, "-c", FRESH_RUN, str(_path(name)), str(npy)], capture_output=True, text=True, check=True
    )
    assert np.array_equal(np.load(npy), traj.data)
    assert json.loads(result.stdout) == json.loads(json.dumps(metrics, default=float))


@pytest.mark.parametrize("name", ["panda-case3e-analytic", "ur5-jointlimit-classic"])  # analytic features
def test_kinematic_arm_reruns_are_bit_identical(name):
    _assert_identical_reruns(name)


def test_mujoco_dynamic_arm_reruns_are_bit_identical():
    _assert_identical_reruns("panda-case3e-dynamic")
