"""Every vision failure of issue 4, through the real servo loop: a rendered Panda scenario with its wrist
renderer replaced by the synthetic rasteriser (the true pose at the q the plant sets), corrupted from
iteration k on. Each run must stop at k with the detector's reason, apply nothing more, and — through the
CLI — exit with code 1 and still write metrics.json and trajectory.csv.

The loop logs no row for an iteration whose measurement failed (there are no features to log), so "nothing
applied at k" is checked directly: rows 0..k-1 only, ``apply`` called k times, and q after the run is the
q measured at k.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import vsredund.api
from vsredund.cli import main
from vsredund.config import load_scenario, scenarios_dir
from vsredund.errors import ScenarioError
from vsredund.record.files import read_trajectory_csv
from vsredund.servo import ServoLoop
from vsredund.spatial import inverse
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import DetectionFailure, detect_square_corners
from vsredund.vision.synthetic import fill_convex_polygon, fill_disc, project_square

SCENARIOS = scenarios_dir()  # the bundled ones (package data)
K = 3  # the iteration at which the corruption starts
BACKGROUND_GREY = 230  # a white that is not saturated, so that "absent" and "saturated" differ

# A corruption draws frame k: (grey image filled with the background, true corners px, k) -> None; it
# draws the target (black) itself, so that it can also move or resize it.
Corruption = Callable[[np.ndarray, np.ndarray, int], None]


def _rendered_panda_scenario() -> Path:
    """A plain rendered Panda scenario, picked at test time (the scenarios are being renamed): kinematic
    mode, analytic desired features, no scheduled occluder, no image corruption; case 3e first."""
    found = []
    for path in sorted(SCENARIOS.glob("*.toml")):
        try:
            s = load_scenario(path)
        except ScenarioError:
            continue  # a file being edited
        plain = (
            s.plant == "panda"
            and s.features == "rendered"
            and s.robot.mode == "kinematic"
            and s.vision.desired == "analytic"
            and s.vision.occluder_at_s is None
            and s.vision.noise_grey_std == 0.0
            and s.vision.blur_px == 0.0
            and s.controller.depth != "estimated"
            and s.joint_limits is None
        )
        if plain:
            found.append(path)
    assert found, f"no plain rendered Panda scenario in {SCENARIOS}"
    return min(found, key=lambda p: ("case3e" not in p.stem, p.stem))


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A temporary copy of the scenario, short: a few iterations past K."""
    text = _rendered_panda_scenario().read_text(encoding="utf-8")
    short = f"max_iterations = {K + 4}"
    text, n = re.subn(r"(?m)^max_iterations\s*=\s*\d+", short, text)
    if n == 0:
        text = short + "\n" + text
    path = tmp_path_factory.mktemp("scenario") / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


class SyntheticWrist:
    """Stands in for the MuJoCo arm inside RenderedFeatures (``set_q``, ``render_wrist``): renders the
    square at the camera pose the plant's kinematics give for the last q set, then applies the corruption
    from iteration ``at`` on. Records the q of every frame."""

    def __init__(self, loop: ServoLoop, corruption: Corruption | None, at: int) -> None:
        self.plant = loop.plant
        self.side_m = float(np.linalg.norm(self.plant.source.corners_target[1] - self.plant.source.corners_target[0]))
        self.corruption = corruption
        self.at = at
        self.q = self.plant.q.copy()
        self.frame_q: list[np.ndarray] = []
        self.last_image: np.ndarray | None = None

    def set_q(self, q: np.ndarray) -> None:
        self.q = np.array(q, dtype=np.float64)

    def render_wrist(self, fovy_deg: float, width: int, height: int) -> np.ndarray:
        camera = PinholeCamera(width, height, fovy_deg)
        T_world_cam, _ = self.plant.kin.camera_pose_and_jacobian(self.q)
        corners_px = project_square(camera, inverse(T_world_cam) @ self.plant.T_world_target, self.side_m)
        k = len(self.frame_q)
        self.frame_q.append(self.q.copy())
        image = np.full((height, width), BACKGROUND_GREY, dtype=np.uint8)
        if self.corruption is None:
            fill_convex_polygon(image, corners_px, 0)
        else:
            self.corruption(image, corners_px, k)
        self.last_image = np.repeat(image[:, :, None], 3, axis=2)  # RGB, as MuJoCo renders
        return self.last_image


def _side_px(corners_px: np.ndarray) -> float:
    return float(np.linalg.norm(corners_px[1] - corners_px[0]))


def _target_then(after: Callable[[np.ndarray, np.ndarray], None] | None) -> Corruption:
    """Draw the target, then from iteration K on apply ``after`` (image, corners)."""

    def corruption(image: np.ndarray, corners_px: np.ndarray, k: int) -> None:
        fill_convex_polygon(image, corners_px, 0)
        if after is not None and k >= K:
            after(image, corners_px)

    return corruption


def _out_of_view(image: np.ndarray, corners_px: np.ndarray, k: int) -> None:
    # The target is drawn shifted towards the right border, 8 px clear of it, then from K on across it by a
    # third of its side: it leaves the view from where it was tracked, as a drifting camera would see it.
    width = image.shape[1]
    shift = (width - 1 - 8) - corners_px[:, 0].max()
    if k >= K:
        shift += 0.8 * _side_px(corners_px)
    fill_convex_polygon(image, corners_px + np.array([shift, 0.0]), 0)


def _fill(grey: int) -> Callable[[np.ndarray, np.ndarray], None]:
    def after(image: np.ndarray, corners_px: np.ndarray) -> None:
        image[:] = grey

    return after


def _white_disc_over_a_corner(image: np.ndarray, corners_px: np.ndarray) -> None:
    fill_disc(image, corners_px[2], 0.3 * _side_px(corners_px), BACKGROUND_GREY)


def _black_disc_over_an_edge(image: np.ndarray, corners_px: np.ndarray) -> None:
    fill_disc(image, (corners_px[0] + corners_px[1]) / 2, 0.15 * _side_px(corners_px), 0)


def _too_small(image: np.ndarray, corners_px: np.ndarray) -> None:
    # The target shrinks about its centre to 12 % of its size in the image (5–10 px sides).
    image[:] = BACKGROUND_GREY
    centre = corners_px.mean(axis=0)
    fill_convex_polygon(image, centre + 0.12 * (corners_px - centre), 0)


def _jumped_to_a_distractor(image: np.ndarray, corners_px: np.ndarray) -> None:
    # From K on the target is hidden and an equal square shows one and a half sides beside it (towards the
    # side with room): the only square in view, far beyond a frame's motion, as if the detector had latched
    # onto another blob. The tracker must refuse it rather than servo on it.
    image[:] = BACKGROUND_GREY
    side, centre = _side_px(corners_px), corners_px.mean(axis=0)
    shift = 1.5 * side if centre[0] + 2.0 * side < image.shape[1] else -1.5 * side
    fill_convex_polygon(image, corners_px + np.array([shift, 0.0]), 0)


STOPS: dict[str, tuple[Corruption, DetectionFailure]] = {
    "jumped to a distractor": (_target_then(_jumped_to_a_distractor), DetectionFailure.JUMPED),
    "partly out of view": (_out_of_view, DetectionFailure.AT_BORDER),
    "white blob over a corner": (_target_then(_white_disc_over_a_corner), DetectionFailure.OCCLUDED),
    "black blob over an edge": (_target_then(_black_disc_over_an_edge), DetectionFailure.OCCLUDED),
    "too small": (_target_then(_too_small), DetectionFailure.TOO_SMALL),
    "absent": (_target_then(_fill(BACKGROUND_GREY)), DetectionFailure.NO_TARGET),
    "all black": (_target_then(_fill(0)), DetectionFailure.TOO_DARK),
    "saturated": (_target_then(_fill(255)), DetectionFailure.SATURATED),
}


def _build(scenario_file: Path, corruption: Corruption | None, at: int = K) -> tuple[ServoLoop, SyntheticWrist]:
    loop = vsredund.build.build_loop(load_scenario(scenario_file))
    wrist = SyntheticWrist(loop, corruption, at)
    loop.plant.source.sim = wrist
    return loop, wrist


def _count_applies(loop) -> list[int]:
    calls = [0]
    apply = loop.plant.apply

    def counting(qdot, dt_s):
        calls[0] += 1
        return apply(qdot, dt_s)

    loop.plant.apply = counting
    return calls


def _assert_stopped_at(loop, wrist: SyntheticWrist, traj, calls: list[int], k: int, reason: DetectionFailure):
    assert not traj.converged
    assert traj.stop_reason == f"target lost ({reason}) at iteration {k}"
    assert f"stopped: target lost ({reason}) at iteration {k}" in traj.events
    # Rows 0..k-1 were measured and applied; the failed measurement at k logged nothing and sent nothing.
    assert traj.data.shape[0] == k
    assert calls[0] == k
    assert len(wrist.frame_q) == k + 1
    np.testing.assert_array_equal(loop.plant.q, wrist.frame_q[k])
    if k > 0:
        assert not np.array_equal(wrist.frame_q[k], wrist.frame_q[0])  # the loop did run before the stop


@pytest.mark.parametrize("case", STOPS)
def test_each_failure_stops_the_loop_at_its_iteration_with_its_reason(scenario_file, case):
    corruption, reason = STOPS[case]
    loop, wrist = _build(scenario_file, corruption)
    calls = _count_applies(loop)
    traj = loop.run()
    _assert_stopped_at(loop, wrist, traj, calls, K, reason)


def _reflected_distractor(loop) -> Corruption:
    """The target, plus from the first frame a copy of it turned by 180° about the centre of the reference
    the tracker starts from (the desired corners): both are then equally near that reference."""
    reference_px = loop.plant.source.tracker.corners_px
    centre = reference_px.mean(axis=0)

    def corruption(image: np.ndarray, corners_px: np.ndarray, k: int) -> None:
        fill_convex_polygon(image, corners_px, 0)
        fill_convex_polygon(image, 2.0 * centre - corners_px, 0)

    return corruption


def test_a_distractor_the_reference_cannot_tell_from_the_target_stops_at_once(scenario_file):
    loop, wrist = _build(scenario_file, None)
    wrist.corruption = _reflected_distractor(loop)
    calls = _count_applies(loop)
    traj = loop.run()
    _assert_stopped_at(loop, wrist, traj, calls, 0, DetectionFailure.AMBIGUOUS)


def test_a_distractor_appearing_away_from_the_tracked_target_is_ignored(scenario_file):
    # Tracking: the previous frame's corners pick the target, clearly nearer than any other square, so the
    # run goes on with sub-pixel features instead of stopping or jumping to the distractor.
    def corruption(image: np.ndarray, corners_px: np.ndarray, k: int) -> None:
        fill_convex_polygon(image, corners_px, 0)
        if k >= K:  # a square half the target's size, two sides to its right (or left, if no room)
            side, centre = _side_px(corners_px), corners_px.mean(axis=0)
            shift = 2.0 * side if centre[0] + 2.5 * side < image.shape[1] else -2.0 * side
            fill_convex_polygon(image, centre + np.array([shift, 0.0]) + 0.5 * (corners_px - centre), 0)

    loop, wrist = _build(scenario_file, corruption)
    traj = loop.run()
    assert traj.stop_reason is None
    assert traj.data.shape[0] == loop.max_iterations
    # The distractor was there and square-like: without a reference the last frame is ambiguous.
    assert detect_square_corners(wrist.last_image).reason == DetectionFailure.AMBIGUOUS
    report = loop.plant.source.report()
    assert report["detection_error_px_max"] < 1.0


@pytest.mark.parametrize("case", ["all black", "white blob over a corner"])
def test_the_cli_exits_1_and_writes_its_outputs(scenario_file, tmp_path, monkeypatch, case):
    corruption, reason = STOPS[case]
    build_loop = vsredund.build.build_loop

    def build_with_synthetic_wrist(scenario, parts):
        loop = build_loop(scenario, parts)
        loop.plant.source.sim = SyntheticWrist(loop, corruption, K)
        return loop

    monkeypatch.setattr(vsredund.api, "build_loop", build_with_synthetic_wrist)  # what `vsredund run` calls
    out = tmp_path / "out"
    assert main(["run", str(scenario_file), "--out", str(out)]) == 1
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["converged"] is False
    assert metrics["stop_reason"] == f"target lost ({reason}) at iteration {K}"
    assert f"stopped: target lost ({reason}) at iteration {K}" in metrics["events"]
    header, data = read_trajectory_csv(out / "trajectory.csv")
    assert data.shape[0] == K == metrics["iterations"]
    np.testing.assert_array_equal(data[:, header.index("iteration")], np.arange(K))
