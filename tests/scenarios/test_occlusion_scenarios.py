"""Occluder scenarios (issue 13): a disc crossing the view on rendered images, P_e vs the large operator
P_lambda + beta + occlusion avoidance, measured; [occluder] / [occlusion_avoidance] validation. The numbers in
the comments are the measured ones of the scenario files."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.config import load_scenario, parse_scenario, resolve_scenario
from vsredund.errors import ScenarioError
from vsredund.metrics import compute_metrics


def test_classic_projector_loses_the_target_to_the_occluder(run_scenario):
    traj = run_scenario("panda-occluder-classic")
    m = compute_metrics(traj)
    assert not m["converged"]
    assert m["stop_reason"].startswith("target lost (occluded)")  # measured at iteration 38
    # the detector is the truth: the run stopped with the disc on a corner, the last margins recorded shrink
    margin = traj["occlusion_margin_px"]
    seen = margin[~np.isnan(margin)]
    assert seen[0] > 40.0 and seen[-1] < 15.0  # measured 57 px at entry, 1.5 px at the last row
    assert m["secondary_active_iterations"] == 0  # P_e filters the task out entirely (J_cam P_e = 0)


def test_large_operator_with_avoidance_dodges_the_occluder_and_converges(run_scenario):
    traj = run_scenario("panda-occluder-large")
    m = compute_metrics(traj)
    assert m["converged"]
    assert m["min_occlusion_margin_px"] > 0.0  # measured 10.6 px (below margin_critical = 15 px, see the docs)
    assert m["secondary_active_iterations"] > 0
    # the task acts while the disc is in view and only then
    margin = traj["occlusion_margin_px"]
    assert np.all(np.isnan(margin[:10]))  # enters at iteration 10
    sec = np.linalg.norm(traj.twist("sec_"), axis=1)
    assert np.all(sec[np.isnan(margin)] == 0.0)


def test_large_operator_without_the_task_loses_the_target():
    """The dodge is the occlusion task's: the same run without [occlusion_avoidance] stops occluded."""
    scenario = load_scenario(resolve_scenario("panda-occluder-large")).with_(occlusion_avoidance=None)
    m = compute_metrics(build_loop(scenario).run())
    assert not m["converged"]
    assert m["stop_reason"].startswith("target lost (occluded)")


_BASE = {
    "name": "x",
    "plant": "panda",
    "camera": {"start": [0, 0, 0.5, 0, 0, 0], "goal": [0, 0, 0.3, 0, 0, 0]},
}
_DISC = {"pose": [0.45, 0.0, 0.2, 0, 0, 0], "radius": 0.01}


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"occluder": {"pose": _DISC["pose"]}}, r"\[occluder\] radius is required"),
        ({"occluder": {**_DISC, "radius": -1.0}}, r"radius"),
        ({"occluder": {**_DISC, "velocity": [1, 0]}}, r"velocity must be 3 numbers"),
        ({"occlusion_avoidance": {}}, r"needs an occluder to avoid"),
        ({"occluder": _DISC, "vision": {"occluder_at": 1.0}}, r"either \[occluder\] .* or \[vision\] occluder_at"),
        ({"occluder": _DISC, "occlusion_avoidance": {"margin_safe": 10.0}}, r"margin_critical must be < margin_safe"),
        ({"occluder": _DISC, "vision": {"features": "analytic"}}, r"\[occluder\] needs rendered features"),
    ],
)
def test_occluder_tables_are_validated_with_clear_errors(changes, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario({**_BASE, **changes}, "s.toml")


def test_occluder_only_for_arm_plants():
    raw = {"name": "x", "plant": "free-camera", "camera": _BASE["camera"], "occluder": _DISC}
    with pytest.raises(ScenarioError, match=r"\[occluder\] only applies to arm plants"):
        parse_scenario(raw, "s.toml")
