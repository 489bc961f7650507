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


# The reference's own sensitivity to round-off: a one-ulp change of every pose entry, at every iteration, is
# the size of the round-off one iteration of either engine makes, and a run that amplifies it (the norm law
# near ‖e‖ = 0 in cases 1a and 2a, the instability the paper shows; the unstable equilibrium of
# paper-degenerate-mean) amplifies the two engines' differences alike. Each element of the compiled run must
# stay within TOL + MARGIN x the spread of these perturbed references around the reference. MARGIN covers an
# engine whose per-iteration round-off is up to 64x a one-ulp state change (measured: the compiled engine
# stays within 1.0x of the spread on AMD EPYC with OpenBLAS's Haswell, Sandybridge and Katmai kernels), so the
# bound does not depend on which BLAS kernels the CPU gets.
MARGIN = 64.0
# Rows compared: while MARGIN x the spread is a small perturbation (≤ LINEAR, against features of order
# 0.1-1); past it the run is in its chaotic tail, where no two implementations agree row by row.
LINEAR = 1e-6
PERTURBED_SEEDS = range(4)


def _nudged_every_iteration(seed: int):
    """FreeCamera.apply followed by a one-ulp step of each pose entry, up or down at random."""
    from vsredund.sim.free_camera import FreeCamera

    apply, rng = FreeCamera.apply, np.random.default_rng(seed)

    def nudged(self, qdot, dt_s):
        applied = apply(self, qdot, dt_s)
        T = self.T_cam_target.copy()
        up = rng.random((3, 4)) < 0.5
        T[:3] = np.where(up, np.nextafter(T[:3], np.inf), np.nextafter(T[:3], -np.inf))
        self.T_cam_target = T
        return applied

    return nudged


def _round_off_spread(run: FreeCameraRun, reference: Trajectory, monkeypatch) -> np.ndarray:
    """Element-wise max |perturbed − reference| over the rows all perturbed runs share: the start's position
    nudged by one ulp either way, and each pose entry nudged by one ulp at every iteration (4 seeds)."""
    from vsredund.kernel import run_free_camera_numpy
    from vsredund.sim.free_camera import FreeCamera

    perturbed = []
    for direction in (np.inf, -np.inf):
        T = run.T_cam_target.copy()
        T[:3, 3] = np.nextafter(T[:3, 3], direction)
        perturbed.append(run_free_camera_numpy(dataclasses.replace(run, T_cam_target=T)))
    for seed in PERTURBED_SEEDS:
        with monkeypatch.context() as patch:
            patch.setattr(FreeCamera, "apply", _nudged_every_iteration(seed))
            perturbed.append(run_free_camera_numpy(run))
    rows = min(len(reference), *(len(t) for t in perturbed))
    return np.max([np.abs(t.data[:rows] - reference.data[:rows]) for t in perturbed], axis=0)


@pytest.mark.parametrize("name", FREE_CAMERA)
def test_compiled_free_camera_agrees_with_numpy(name, monkeypatch):
    reference = numpy_reference(name)
    run = free_camera_run(load_scenario(scenario_paths()[name]))
    compiled = run_free_camera_compiled(run)
    assert compiled.columns == column_names(8, None) == reference.columns
    spread = _round_off_spread(run, reference, monkeypatch)
    beyond = np.flatnonzero(MARGIN * spread.max(axis=1) > LINEAR)
    rows = min(len(compiled), len(spread) if beyond.size == 0 else int(beyond[0]))
    # not vacuous: every scenario's first 150 rows (all 25 of paper-degenerate-mean) stay in the linear regime
    assert rows >= min(150, len(reference)), f"{name}: round-off leaves the linear regime at row {rows}"
    excess = np.abs(compiled.data[:rows] - reference.data[:rows]) - (TOL + MARGIN * spread[:rows])
    assert excess.max() <= 0, f"{name}: row {np.unravel_index(excess.argmax(), excess.shape)[0]} beyond the bound"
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
    assert scalars["pg_norm_ratio"] == pytest.approx(np.linalg.norm(step.projector @ g) / np.linalg.norm(g), abs=TOL)
    assert scalars["pg_along_g"] == pytest.approx((step.projector @ g) @ g / (g @ g), abs=TOL)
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
