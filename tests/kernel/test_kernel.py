"""The compiled engine against the numpy reference: every free-camera scenario, every logged column."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from vsredund.config import load_scenario, scenario_paths
from vsredund.control import ConstantJointVelocity, ControllerConfig, RedundancyController
from vsredund.kernel import FreeCameraRun, compiled_control_law, free_camera_run, run_free_camera_compiled
from vsredund.trajectory import Trajectory, column_names

FREE_CAMERA = sorted(name for name, path in scenario_paths().items() if load_scenario(path).plant == "free-camera")
TOL = 1e-12


def numpy_reference(scenario_name: str) -> Trajectory:
    """The reference run (the one place that uses the build API, renamed at merge)."""
    from vsredund.build import build_loop

    return build_loop(load_scenario(scenario_paths()[scenario_name])).run()


def _reproducible_rows(run: FreeCameraRun, reference: Trajectory) -> int:
    """How many leading rows the reference itself reproduces to TOL when its start moves by one ulp.

    The norm law near ‖e‖ = 0 (cases 1a, 2a: the instability the paper shows) amplifies round-off by orders
    of magnitude per iteration, so no two implementations can agree there beyond the point where the
    reference disagrees with itself; everywhere else this is every row.
    """
    from vsredund.kernel import run_free_camera_numpy

    T = run.T_cam_target.copy()
    T[:3, 3] = np.nextafter(T[:3, 3], np.inf)
    nudged = run_free_camera_numpy(dataclasses.replace(run, T_cam_target=T))
    rows = min(len(nudged), len(reference))
    bad = np.flatnonzero(np.abs(nudged.data[:rows] - reference.data[:rows]).max(axis=1) > TOL)
    return rows if bad.size == 0 else int(bad[0])


@pytest.mark.parametrize("name", FREE_CAMERA)
def test_compiled_free_camera_agrees_with_numpy(name):
    reference = numpy_reference(name)
    run = free_camera_run(load_scenario(scenario_paths()[name]))
    compiled = run_free_camera_compiled(run)
    assert compiled.columns == column_names(8, None) == reference.columns
    rows = _reproducible_rows(run, reference)
    # paper-degenerate-mean sits on an unstable equilibrium for its 25 rows: its only motion is round-off
    # growing ~1.5x per iteration, which a one-ulp nudge moves by more than TOL after 18 rows (measured)
    least = 15 if name == "paper-degenerate-mean" else 150
    assert rows >= least, f"{name}: the reference reproduces only {rows} rows under a one-ulp change"
    np.testing.assert_allclose(compiled.data[:rows], reference.data[:rows], rtol=0, atol=TOL)
    if rows == len(reference):  # not chaotic: the whole run and its outcome agree
        assert len(compiled) == len(reference)
        assert (compiled.converged, compiled.stop_reason, compiled.events) == (
            reference.converged,
            reference.stop_reason,
            reference.events,
        )
    assert compiled.has_secondary == reference.has_secondary and compiled.dt_s == reference.dt_s


def _run(**changes) -> FreeCameraRun:
    return dataclasses.replace(free_camera_run(load_scenario(scenario_paths()["paper-case2b"])), **changes)


@pytest.mark.parametrize(
    "changes",
    [
        {"max_linear_speed": 0.02, "max_angular_speed_rad": 0.05},  # saturation every iteration at first
        {"depth_mode": "desired", "gain_schedule": "beta"},
        {"depth_mode": "mean", "law": "blend", "gain_schedule": "error-norm", "max_iterations": 300},
        {"divergence_factor": 1.01},  # stops as diverged
        {"T_cam_target": np.diag([1.0, 1.0, -1.0, 1.0]) @ _run().T_cam_target},  # target behind the camera
    ],
)
def test_compiled_stops_and_options_agree_with_numpy(changes):
    from vsredund.kernel import run_free_camera_numpy

    run = _run(**{k: (v if not isinstance(v, str) else type(getattr(_run(), k))(v)) for k, v in changes.items()})
    reference = run_free_camera_numpy(run)
    compiled = run_free_camera_compiled(run)
    assert len(compiled) == len(reference)
    np.testing.assert_allclose(compiled.data, reference.data, rtol=0, atol=TOL)
    assert (compiled.converged, compiled.stop_reason, compiled.events) == (
        reference.converged,
        reference.stop_reason,
        reference.events,
    )


@pytest.mark.parametrize(
    "config", [{}, {"law": "blend"}, {"law": "norm", "projector": "norm"}, {"projector": "classic"}]
)
@pytest.mark.parametrize("seed", range(3))
def test_compiled_arm_law_agrees_with_the_controller(config, seed):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(8, 7))  # an arm: 7 joints, rank 7 ≤ 8 features
    e = rng.normal(size=8) * 0.1 * (seed + 1)
    g = rng.normal(size=7)
    cfg = ControllerConfig(**config, e0=0.05, e1=0.4)
    step = RedundancyController(cfg, [ConstantJointVelocity(g)]).compute(e, J)
    qdot, qdot_main, qdot_sec, scalars = compiled_control_law(
        e, J, g, cfg.law, cfg.projector, gain=cfg.gain, e0=0.05, e1=0.4
    )
    np.testing.assert_allclose(qdot, step.qdot, rtol=0, atol=TOL)
    np.testing.assert_allclose(qdot_main, step.qdot_main, rtol=0, atol=TOL)
    np.testing.assert_allclose(qdot_sec, step.projector @ g, rtol=0, atol=TOL)  # P formed by the reference
    assert scalars["error_norm"] == pytest.approx(np.linalg.norm(e), abs=TOL)
    assert scalars["law_weight"] == pytest.approx(step.law_weight, abs=TOL)
    assert scalars["secondary_ratio"] == pytest.approx(np.linalg.norm(step.projector @ g) / np.linalg.norm(g), abs=TOL)
    assert scalars["secondary_fraction"] == pytest.approx((step.projector @ g) @ g / (g @ g), abs=TOL)
    assert scalars["g_norm"] == pytest.approx(np.linalg.norm(g), abs=TOL)


def test_compiled_arm_law_cuts_small_singular_values_like_pinv():
    rng = np.random.default_rng(4)
    J = rng.normal(size=(8, 3)) @ rng.normal(size=(3, 7)) + 1e-9 * rng.normal(size=(8, 7))  # rank 3 + noise
    e, g = rng.normal(size=8), rng.normal(size=7)
    _, qdot_main, qdot_sec, _ = compiled_control_law(e, J, g, "classic", "classic")
    J_pinv = np.linalg.pinv(J, rcond=1e-6)
    np.testing.assert_allclose(qdot_main, -0.5 * J_pinv @ e, rtol=0, atol=1e-9)
    np.testing.assert_allclose(qdot_sec, g - J_pinv @ (J @ g), rtol=0, atol=1e-9)


def test_without_numba_the_compiled_engine_falls_back_with_one_line(tmp_path):
    """numba hidden from the import system: a notice on stderr, and the numpy reference's trajectory."""
    script = (
        "import sys; sys.modules['numba'] = None\n"
        "from vsredund.kernel import free_camera_run, run_free_camera_compiled, NUMBA_AVAILABLE\n"
        "from vsredund.config import load_scenario, scenario_paths\n"
        "assert not NUMBA_AVAILABLE\n"
        "t = run_free_camera_compiled(free_camera_run(load_scenario(scenario_paths()['paper-case2b'])))\n"
        "import numpy as np; np.save(sys.argv[1], t.data)\n"
    )
    out = tmp_path / "data.npy"
    proc = subprocess.run([sys.executable, "-c", script, str(out)], capture_output=True, text=True, check=True)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "numba cannot be imported" in lines[0] and "numpy reference" in lines[0]
    np.testing.assert_array_equal(np.load(out), numpy_reference("paper-case2b").data)
