"""The per-process pool of built arms: a reused arm is indistinguishable from a fresh build, a rendered run
on it gives the trajectory of a run in a fresh process, and two live runs never share an arm."""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from vsredund.api import load
from vsredund.build import build_loop
from vsredund.sim.mujoco import MujocoArm, pool

# a short rendered run with the occluder entering (it moves and resizes a geom) and the taught s* (renders
# at the goal): what a run changes in the model and the data, for the next run to inherit if reset missed it
SCENARIO = "panda-occluded"
ITERATIONS = 80  # the occluder enters at iteration 50, the target is lost at once


def _scenario():
    return load(SCENARIO).with_(max_iterations=ITERATIONS, vision={"desired": "taught"})


def _trajectory_columns(trajectory) -> dict[str, object]:
    columns: dict[str, object] = {n: np.asarray(trajectory[n], dtype=float).tolist() for n in trajectory.columns}
    return columns | {"stop_reason": trajectory.stop_reason}


def _arrays(obj) -> dict[str, np.ndarray]:
    return {name: value for name in dir(obj) if isinstance(value := getattr(obj, name), np.ndarray)}


@pytest.fixture(autouse=True)
def _empty_pool():
    gc.collect()  # arms of earlier tests' loops go back to the pool: forget them
    pool.clear()
    yield
    gc.collect()
    pool.clear()


def test_a_reset_arm_equals_a_fresh_build_in_every_model_and_data_array() -> None:
    loop = build_loop(_scenario())
    arm = loop.plant.sim
    loop.run()
    arm.step_dynamic(np.full(arm.n, 0.1), 0.04)  # physics too: time, warm start, actuator state
    arm.reset()
    fresh = MujocoArm(arm.description, offscreen_samples=4)
    for what, reused, built in (("model", arm.model, fresh.model), ("data", arm.data, fresh.data)):
        a, b = _arrays(reused), _arrays(built)
        assert a.keys() == b.keys()
        differing = [name for name in a if not np.array_equal(a[name], b[name], equal_nan=True)]
        assert differing == [], f"{what} arrays differ from a fresh build after reset: {differing}"
    fresh.close()


def test_the_same_rendered_run_twice_in_a_process_and_in_a_fresh_process_is_identical(tmp_path: Path) -> None:
    first_loop = build_loop(_scenario())
    first_arm = first_loop.plant.sim
    first = _trajectory_columns(first_loop.run())
    del first_loop
    gc.collect()  # the plant is gone: its arm is back in the pool
    second_loop = build_loop(_scenario())
    assert second_loop.plant.sim is first_arm  # reused, not rebuilt
    second = _trajectory_columns(second_loop.run())
    out = tmp_path / "fresh.json"
    code = (
        "import json, sys, numpy as np\n"
        "from vsredund.api import load\n"
        "from vsredund.build import build_loop\n"
        f"sc = load({SCENARIO!r}).with_(max_iterations={ITERATIONS}, vision={{'desired': 'taught'}})\n"
        "t = build_loop(sc).run()\n"
        "cols = {n: np.asarray(t[n], dtype=float).tolist() for n in t.columns} | {'stop_reason': t.stop_reason}\n"
        "open(sys.argv[1], 'w').write(json.dumps(cols))\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    subprocess.run([sys.executable, "-c", code, str(out)], check=True, env=env, capture_output=True)
    fresh = json.loads(out.read_text())
    assert "occluded" in str(first["stop_reason"])  # the occluder entered: the case reset must undo
    # every column, exactly; the occlusion margin is NaN while the disc is out of view: compared as text
    assert json.dumps(first) == json.dumps(second) == json.dumps(fresh)


def test_two_live_loops_never_share_an_arm() -> None:
    a, b = build_loop(_scenario()), build_loop(_scenario())
    assert a.plant.sim is not b.plant.sim
