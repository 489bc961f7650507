"""Obstacle scenarios (issue 13): P_e vs the large operator P_lambda + beta + obstacle avoidance, measured;
[[obstacles]] / [obstacle_avoidance] validation. The numbers are the measured ones of the scenario files."""

from __future__ import annotations

import pytest

from vsredund.build import build_loop
from vsredund.config import load_scenario, parse_scenario, resolve_scenario
from vsredund.errors import ScenarioError
from vsredund.metrics import compute_metrics

D_CRITICAL_M = 0.03  # [obstacle_avoidance] d_critical of the obstacle scenarios


def test_ur5_classic_projector_cannot_avoid_and_stops_on_the_collision(run_scenario):
    m = compute_metrics(run_scenario("ur5-obstacle-classic"))
    assert not m["converged"]
    assert m["stop_reason"].startswith("collision: link wrist_3_link and obstacle #0 touch")
    assert "command not applied" in m["stop_reason"]
    assert m["min_obstacle_distance"] < D_CRITICAL_M  # measured 0.0002 m before the refused step


def test_ur5_large_operator_with_avoidance_dodges_the_sphere_and_converges(run_scenario):
    m = compute_metrics(run_scenario("ur5-obstacle-large"))
    assert m["converged"]
    assert m["min_obstacle_distance"] > D_CRITICAL_M  # measured 0.0358 m
    assert m["secondary_active_iterations"] > 0


def test_ur5_large_operator_without_the_task_hits_the_sphere():
    """The dodge is the avoidance task's: the same run without [obstacle_avoidance] collides."""
    scenario = load_scenario(resolve_scenario("ur5-obstacle-large")).with_(obstacle_avoidance=None)
    m = compute_metrics(build_loop(scenario).run())
    assert not m["converged"]
    assert m["stop_reason"].startswith("collision:")


_BASE = {
    "name": "x",
    "plant": "ur5",
    "camera": {"start": [0, 0, 0.5, 0, 0, 0], "goal": [0, 0, 0.3, 0, 0, 0]},
    "vision": {"features": "analytic"},
}
_SPHERE = {"shape": "sphere", "size": [0.02], "pose": [0.5, 0.0, 0.4, 0, 0, 0]}


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"obstacles": [{**_SPHERE, "size": [0.02, 0.1]}]}, r"obstacles #0: .*size of a sphere must be 1 positive"),
        ({"obstacles": [{**_SPHERE, "shape": "cone"}]}, r"shape = 'cone' is not one of"),
        ({"obstacles": [{**_SPHERE, "velocity": [0, 1]}]}, r"velocity must be 3 numbers"),
        ({"obstacles": [{k: v for k, v in _SPHERE.items() if k != "pose"}]}, r"\[obstacles\] pose is required"),
        ({"obstacles": {"shape": "sphere"}}, r"must be an array of tables: write \[\[obstacles\]\]"),
        ({"obstacle_avoidance": {"d_safe": 0.05}}, r"needs at least one \[\[obstacles\]\]"),
        ({"obstacles": [_SPHERE], "obstacle_avoidance": {"d_safe": 0.02}}, r"d_critical must be < d_safe"),
        ({"obstacles": [_SPHERE], "obstacle_avoidance": {"d_saf": 0.1}}, r"unknown key"),
    ],
)
def test_obstacle_tables_are_validated_with_clear_errors(changes, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario({**_BASE, **changes}, "s.toml")


def test_obstacles_only_for_arm_plants():
    raw = {"name": "x", "plant": "free-camera", "camera": _BASE["camera"], "obstacles": [_SPHERE]}
    with pytest.raises(ScenarioError, match=r"\[\[obstacles\]\] only applies to arm plants"):
        parse_scenario(raw, "s.toml")


def test_obstacles_round_trip_as_an_array_of_tables():
    s = parse_scenario({**_BASE, "obstacles": [_SPHERE, {**_SPHERE, "shape": "box", "size": [0.1, 0.1, 0.1]}]}, "s")
    data = s.to_mapping()
    assert [o["shape"] for o in data["obstacles"]] == ["sphere", "box"]
    assert parse_scenario(data, "again") == s


def test_ur5_late_obstacle_is_crossed_only_after_the_switch_to_P_e_and_cannot_be_avoided():
    """The arm enters the band late (measured: k = 133, λ̄ = 0.40, where the task slows the approach) and
    crosses d_critical only once λ̄ = 0, i.e. under P_e = 0, where the task is filtered out: the run converges
    with the camera housing closer than d_critical (measured 0.0200 m), as the goal imposes."""
    scenario = load_scenario(resolve_scenario("ur5-obstacle-late"))
    assert scenario.obstacle_avoidance is not None
    d_safe = scenario.obstacle_avoidance.d_safe
    loop = build_loop(scenario)
    first_in_band = first_critical = None
    for k in range(scenario.max_iterations):
        it = loop.step(k)
        prox = it.measurement.proximity
        assert prox is not None
        i = int(prox.distance_m.argmin())
        if first_in_band is None and prox.distance_m[i] < d_safe:
            first_in_band = it
        if first_critical is None and prox.distance_m[i] < D_CRITICAL_M:
            first_critical = it
        nearest = prox.labels[i], float(prox.distance_m[i])
        if it.outcome.value != "continue":
            break
    assert it.outcome.value == "converged"
    assert first_in_band is not None and first_in_band.k > 100  # far from the sphere for the first 4 s
    assert first_critical is not None and first_critical.step.projector_weight == 0.0  # P = P_e there
    assert nearest[0] == "link tool0 and obstacle #0"  # the camera housing, on the flange
    assert nearest[1] == pytest.approx(0.020, abs=1e-3)


def test_panda_classic_self_motion_cannot_move_the_hand_that_carries_the_camera(run_scenario):
    m = compute_metrics(run_scenario("panda-obstacle-classic"))
    assert m["converged"]
    assert m["min_obstacle_distance"] < D_CRITICAL_M  # measured 0.0031 m
    without = load_scenario(resolve_scenario("panda-obstacle-classic")).with_(obstacle_avoidance=None)
    assert compute_metrics(build_loop(without).run())["min_obstacle_distance"] == pytest.approx(
        m["min_obstacle_distance"], abs=1e-9
    )


def test_panda_large_operator_keeps_the_hand_at_the_stop_point_and_converges(run_scenario):
    m = compute_metrics(run_scenario("panda-obstacle-large"))
    assert m["converged"]
    assert m["min_obstacle_distance"] > D_CRITICAL_M  # measured 0.0536 m, the task's stop point 0.0535 m
