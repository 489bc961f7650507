"""The loop closed on rendered images: accuracy is reported, convergence to the detection-noise bound,
taught desired features and estimated depths, and a lost target (occluded, out of view) stops the run
safely (nothing applied, reason recorded, outputs written, exit 1)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vsredund.cli import main
from vsredund.config import load_scenario, parse_scenario, scenario_paths, scenarios_dir
from vsredund.errors import ScenarioError
from vsredund.metrics import compute_metrics
from vsredund.record.files import read_trajectory_csv

pytestmark = pytest.mark.slow  # rendered wrist images: MuJoCo's software rasteriser

SCENARIOS = scenarios_dir()  # the bundled ones (package data)
RENDERED = [n for n, p in scenario_paths().items() if load_scenario(p).features == "rendered"]


def test_rendered_panda_converges_to_the_detection_noise_bound(run_scenario):
    m = compute_metrics(run_scenario("panda-case3e"))
    assert m["converged"]
    assert m["final_error_norm"] < 2e-3
    assert m["detection_error_px"] < 0.2 and m["detection_error_px_max"] < 1.0
    assert m["secondary_active_iterations"] > 50


def test_target_out_of_view_stops_safely(tmp_path):
    text = (SCENARIOS / "panda-case3e.toml").read_text()
    text = text.replace("start = [-0.06, 0.06, 0.6, 0, 0, 0]", "start = [0.42, 0.06, 0.6, 0, 0, 0]")
    path = tmp_path / "lost.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 1
    metrics = json.loads((out / "metrics.json").read_text())
    assert not metrics["converged"]
    assert "target lost (target touches the image border) at iteration 0" in metrics["stop_reason"]
    _, data = read_trajectory_csv(out / "trajectory.csv")
    assert data.shape[0] == 0  # lost at the very first frame: no row, no command was ever applied


def test_arm_scenarios_are_rendered_by_default_and_analytic_stays_selectable():
    raw = {"name": "x", "plant": "panda", "camera": {"start": [0, 0, 0.6, 0, 0, 0], "goal": [0, 0, 0.3, 0, 0, 0]}}
    assert parse_scenario(raw, "f.toml").features == "rendered"
    assert parse_scenario({**raw, "vision": {"features": "analytic"}}, "f.toml").features == "analytic"
    assert parse_scenario({**raw, "plant": "free-camera"}, "f.toml").features == "analytic"
    assert {"panda-case3e", "panda-case2b", "ur5-case3e", "panda-taught", "panda-occluded"} <= set(RENDERED)
    assert load_scenario(SCENARIOS / "panda-case3e-analytic.toml").features == "analytic"


@pytest.mark.parametrize("name", RENDERED)
def test_every_rendered_scenario_reports_its_detection_error(run_scenario, name):
    m = compute_metrics(run_scenario(name))
    assert 0.0 < m["detection_error_px"] < 0.2 and m["detection_error_px"] <= m["detection_error_px_max"] < 1.0
    if m["converged"]:
        assert m["final_error_norm"] < load_scenario(SCENARIOS / f"{name}.toml").tolerance


def _run_cli(tmp_path, name):
    out = tmp_path / name
    code = main(["run", name, "--out", str(out)])
    metrics = json.loads((out / "metrics.json").read_text())
    header, data = read_trajectory_csv(out / "trajectory.csv")
    return code, metrics, header, data


@pytest.mark.parametrize(
    ("name", "reason", "iteration"),
    [("panda-occluded", "occluded", 50), ("panda-out-of-view", "target touches the image border", 26)],
)
def test_lost_target_stops_safely_with_the_right_reason(tmp_path, name, reason, iteration):
    code, metrics, header, data = _run_cli(tmp_path, name)
    assert code == 1
    assert not metrics["converged"]
    expected = f"target lost ({reason}) at iteration {iteration}"
    assert metrics["stop_reason"] == expected
    assert f"stopped: {expected}" in metrics["events"]
    assert "detection_error_px" in metrics and "detection_error_px_max" in metrics
    # the frame of the stopping iteration gave no features: no row, no command; every logged row was applied
    it = data[:, header.index("iteration")]
    assert it.tolist() == list(range(iteration))
    assert np.all(data[:, header.index("saturation_scale")] > 0.0)
    # occlusion_margin_px (scenarios with an occluder) is NaN, "no value", while the disc is out of view
    measured = [i for i, name in enumerate(header) if name != "occlusion_margin_px"]
    assert np.all(np.isfinite(data[:, measured]))


def test_nothing_is_applied_after_the_target_is_lost():
    from vsredund.build import build_loop

    loop = build_loop(load_scenario(SCENARIOS / "panda-occluded.toml"))
    traj = loop.run()
    last = traj.data[-1]
    q_cols = [traj.columns.index(f"q_{i + 1}") for i in range(loop.plant.n_dof)]
    qdot_cols = [traj.columns.index(f"qdot_{i + 1}") for i in range(loop.plant.n_dof)]
    # the plant is exactly where the last applied command (row 49) took it: nothing was sent at iteration 50
    np.testing.assert_allclose(loop.plant.q, last[q_cols] + last[qdot_cols] * loop.dt_s, rtol=0, atol=1e-12)


def test_taught_desired_features_and_estimated_depth_converge(run_scenario):
    traj = run_scenario("panda-taught")
    m = compute_metrics(traj)
    assert m["converged"] and m["final_error_norm"] < 2e-3
    assert m["taught_error_px"] < 0.5  # the taught corners are within sub-pixel noise of the goal's projection
    assert m["depth_error_mm"] < 1.5 and m["depth_error_mm_max"] < 5.0  # estimated Z along the run vs the truth
    analytic_goal = load_scenario(SCENARIOS / "panda-case3e.toml")
    s_star_analytic = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]).reshape(-1)
    assert analytic_goal.camera.goal == load_scenario(SCENARIOS / "panda-taught.toml").camera.goal
    assert 0.0 < np.abs(traj.s_star - s_star_analytic).max() < 0.5 / 207.8  # from the image, not the model


@pytest.mark.parametrize(
    ("vision", "depth", "message"),
    [
        ({"features": "analytic"}, "estimated", "[controller] depth = 'estimated' needs rendered features"),
        ({"features": "analytic", "desired": "taught"}, "current", "[vision] desired = 'taught' needs rendered"),
        ({"features": "analytic", "occluder_at": 1.0}, "current", "[vision] occluder_at needs rendered features"),
        ({"occluder_at": -1.0}, "current", "[vision] occluder_at must be >= 0"),
        (None, "estimated", "[controller] depth = 'estimated' needs rendered features"),
    ],
)
def test_image_only_options_need_rendered_features(vision, depth, message):
    raw = {
        "name": "x",
        "plant": "panda" if vision is not None else "free-camera",
        "camera": {"start": [0, 0, 0.6, 0, 0, 0], "goal": [0, 0, 0.3, 0, 0, 0]},
        "controller": {"depth": depth},
    }
    if vision is not None:
        raw["vision"] = vision
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(raw, "f.toml")
    assert str(exc.value).startswith("f.toml") and message in str(exc.value)


def test_occluder_is_out_of_sight_until_placed():
    from vsredund.sim.mujoco import MujocoArm

    with MujocoArm("panda") as arm:
        before = arm.render_wrist(60.0, 160, 120).copy()
        T = arm.camera_pose()
        arm.place_occluder(T[:3, 3] + 0.1 * T[:3, 2], T[:3, 2], 0.3)  # 10 cm in front of the camera, wide
        covered = arm.render_wrist(60.0, 160, 120).copy()
        arm.hide_occluder()
        after = arm.render_wrist(60.0, 160, 120)
    assert np.array_equal(before, after)
    assert covered.mean() < 40 < before.mean()  # the dark disc fills the view


def test_supersampled_antialiasing_is_a_box_filter_of_the_larger_render(tmp_path):
    """[vision] antialiasing = "supersample": the wrist image is the 2×2 mean of a 2× larger render, and the
    corners detected on it stay sub-pixel accurate."""

    from vsredund.build import build_loop
    from vsredund.config import load_scenario
    from vsredund.vision.rendered import SUPERSAMPLE, render_wrist_image

    scenario = load_scenario(SCENARIOS / "panda-case3e.toml").with_(
        vision={"antialiasing": "supersample"}, max_iterations=5
    )
    loop = build_loop(scenario)
    sim, camera = loop.plant.sim, loop.plant.source.camera
    assert loop.plant.source.supersample == SUPERSAMPLE == 2
    assert sim.model.vis.quality.offsamples == 0
    small = render_wrist_image(sim, camera, 2).astype(float)
    big = sim.render_wrist(camera.fovy_deg, 2 * camera.width_px, 2 * camera.height_px).astype(float)
    box = big.reshape(camera.height_px, 2, camera.width_px, 2, 3).mean(axis=(1, 3))
    assert np.max(np.abs(small - box)) <= 1.0  # uint8 rounding only
    traj = loop.run()
    m = compute_metrics(traj)
    assert m["stop_reason"] is None and m["detection_error_px_max"] < 0.6


def test_a_quadrilateral_that_is_not_the_square_stops_the_run():
    """A clean four-sided blob of the wrong shape (e.g. the square merged with a dark link of the robot) is
    not servoed on: no square of the known side explains the corners, so the target counts as lost."""
    import pytest

    from vsredund.errors import ServoStop
    from vsredund.spatial import pose_from_vector
    from vsredund.vision.camera import PinholeCamera
    from vsredund.vision.features import square_corners
    from vsredund.vision.rendered import RenderedFeatures
    from vsredund.vision.synthetic import fill_convex_polygon, project_square

    camera = PinholeCamera(320, 240, 60.0)
    side_m = 0.12
    T = pose_from_vector(np.array([-0.02, 0.01, 0.4, 5.0, -3.0, 10.0]))
    true_px = project_square(camera, T, side_m)

    class FakeSim:
        def __init__(self, corners_px):
            self.corners_px = corners_px

        def set_q(self, q):
            pass

        def render_wrist(self, fovy_deg, width, height):
            image = np.full((height, width), 255, np.uint8)
            fill_convex_polygon(image, self.corners_px, 0)
            return np.repeat(image[:, :, None], 3, axis=2)

    def source(corners_px):
        return RenderedFeatures(
            FakeSim(corners_px),
            camera,
            square_corners(side_m),
            camera.normalized_from_pixels(true_px).reshape(-1),
            side_m=side_m,
        )

    assert source(true_px).features(np.zeros(7), T).corners_px is not None  # the real square passes
    kite = true_px.copy()
    kite[2] += (true_px[2] - true_px.mean(axis=0)) * 0.25  # one corner pulled out: still convex, not a square
    with pytest.raises(ServoStop, match="does not fit the corners"):
        source(kite).features(np.zeros(7), T)
