"""Outcome parity of the engines: the compiled kernel stops where the numpy loop stops, for the same reason
(its guards included), and lowers every setting of the loop the one assembly built."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.cli import main
from vsredund.config import Law, Projector, Scenario, load_scenario, scenario_paths
from vsredund.control import ConstantJointVelocity, RedundancyController
from vsredund.kernel import (
    NUMBA_AVAILABLE,
    FreeCameraRun,
    free_camera_run,
    lower,
    numpy_loop,
    run_free_camera_compiled,
    run_free_camera_numpy,
)
from vsredund.servo import ServoLoop
from vsredund.trajectory import Trajectory

pytestmark = pytest.mark.skipif(not NUMBA_AVAILABLE, reason="the compiled engine needs numba")

FREE_CAMERA = sorted(name for name, path in scenario_paths().items() if load_scenario(path).plant == "free-camera")


def _scenario(name: str) -> Scenario:
    return load_scenario(scenario_paths()[name])


def _outcome(t: Trajectory) -> tuple[int, bool, str | None, list[str]]:
    return len(t), t.converged, t.stop_reason, list(t.events)


@pytest.mark.parametrize("name", FREE_CAMERA)
def test_every_bundled_free_camera_scenario_ends_alike_on_both_engines(name):
    scenario = _scenario(name)
    assert _outcome(run_free_camera_compiled(free_camera_run(scenario))) == _outcome(build_loop(scenario).run())


# the settings a sweep varies: guards, saturations, gains, the switch (and the laws they act with)
_BASES = ("paper-case2b", "paper-case1b", "paper-case3e", "paper-case2b-mean")


def _variant(rng: np.random.Generator) -> Scenario:
    def log_uniform(low: float, high: float) -> float:
        return float(np.exp(rng.uniform(np.log(low), np.log(high))))

    e0 = float(rng.uniform(0.0, 0.2))
    changes = {
        # the bundled runs command up to ~0.56 m/s and ~50 deg/s: these bounds trip at some iteration or never
        "max_command_linear_speed": log_uniform(0.05, 2.0),
        "max_command_angular_speed": log_uniform(2.0, 200.0),
        "max_linear_speed": None if rng.random() < 0.3 else log_uniform(0.01, 1.0),
        "max_angular_speed": None if rng.random() < 0.3 else log_uniform(1.0, 100.0),
        "controller": {
            "gain": log_uniform(0.1, 3.0),
            "e0": e0,
            "e1": e0 + log_uniform(0.02, 0.6),
            "switch": str(rng.choice(["paper", "visp"])),
            "gain_schedule": str(rng.choice(["constant", "error-norm", "beta"])),
            "law": str(rng.choice(["classic", "blend"])),
        },
        "max_iterations": 600,
    }
    return _scenario(str(rng.choice(_BASES))).with_(changes)


@pytest.mark.parametrize("seed", range(40))
def test_random_variants_of_guards_saturations_gains_and_switch_end_alike(seed):
    scenario = _variant(np.random.default_rng(seed))
    compiled = run_free_camera_compiled(free_camera_run(scenario))
    reference = build_loop(scenario).run()
    assert _outcome(compiled) == _outcome(reference), scenario


def test_the_variants_exercise_the_guards():
    """The 40 variants above are not all alike: some are stopped by the runaway guard, some converge."""
    outcomes = [build_loop(_variant(np.random.default_rng(seed))).run() for seed in range(40)]
    reasons = [t.stop_reason or "" for t in outcomes]
    assert any(r.startswith("runaway command at iteration 0") for r in reasons)
    assert any(r.startswith("runaway command at iteration") and " 0:" not in r for r in reasons)
    assert any(t.converged for t in outcomes)


def _run_cli(tmp_path, scenario_file, engine):
    out = tmp_path / engine
    code = main(["run", str(scenario_file), "--engine", engine, "--out", str(out)])
    return code, json.loads((out / "metrics.json").read_text(encoding="utf-8"))


def test_the_runaway_guard_of_the_issue_stops_both_engines_at_iteration_0(tmp_path, capsys):
    """Issue 23: max_command_linear_speed = 0.05 on paper-case2b stopped the numpy loop and not the kernel."""
    source = scenario_paths()["paper-case2b"].read_text(encoding="utf-8")
    scenario_file = tmp_path / "guarded.toml"
    scenario_file.write_text("max_command_linear_speed = 0.05\n" + source, encoding="utf-8")
    numpy_code, numpy_metrics = _run_cli(tmp_path, scenario_file, "numpy")
    compiled_code, compiled_metrics = _run_cli(tmp_path, scenario_file, "compiled")
    assert numpy_code == compiled_code == 1
    assert compiled_metrics["stop_reason"] == numpy_metrics["stop_reason"]
    assert compiled_metrics["events"] == numpy_metrics["events"]
    assert compiled_metrics["iterations"] == numpy_metrics["iterations"] == 1
    # the speed named is the first command of the unguarded run, ‖v‖ of its twist (m/s)
    unguarded = build_loop(_scenario("paper-case2b")).run()
    v_mps = math.hypot(*(unguarded[c][0] for c in ("vx", "vy", "vz")))
    expected = f"runaway command at iteration 0: ‖v‖ = {v_mps:.3g} m/s > 0.05 m/s (likely cause: "
    assert compiled_metrics["stop_reason"].startswith(expected)
    assert "stopped: " + compiled_metrics["stop_reason"] in capsys.readouterr().out


def test_the_angular_guard_and_a_later_stop_are_worded_alike():
    """‖ω‖ beyond its bound at a later iteration: the same iteration and the same message (deg/s)."""
    scenario = _scenario("paper-case1b").with_(max_command_angular_speed=6.0)  # ‖ω‖ peaks at 9.6 deg/s
    reference = build_loop(scenario).run()
    assert re.match(r"runaway command at iteration [1-9]\d*: ‖ω‖", reference.stop_reason or "")
    assert _outcome(run_free_camera_compiled(free_camera_run(scenario))) == _outcome(reference)


def _same_run(a: FreeCameraRun, b: FreeCameraRun) -> bool:
    for f in dataclasses.fields(FreeCameraRun):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if x is None or y is None or not np.array_equal(x, y):
                return False
        elif x != y:
            return False
    return True


@pytest.mark.parametrize("name", FREE_CAMERA)
def test_the_numpy_loop_of_a_lowered_run_is_the_assembled_loop(name):
    """numpy_loop(run) (the reference of a FreeCameraRun) has every setting build_loop gave, guards included:
    lowering it again gives the same run, and the loop fields compare equal one by one."""
    scenario = _scenario(name).with_(max_command_linear_speed=3.0, max_command_angular_speed=300.0)
    built = build_loop(scenario)
    run = lower(built)
    rebuilt = numpy_loop(run)
    assert _same_run(lower(rebuilt), run)
    for f in dataclasses.fields(ServoLoop):
        if f.name in ("plant", "controller", "task"):
            continue  # objects: compared through what lower() reads of them
        x, y = getattr(built, f.name), getattr(rebuilt, f.name)
        assert np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y, f.name
    assert run.max_command_linear_speed_mps == 3.0 and run.max_command_angular_speed_rad_s == math.radians(300.0)


def test_lower_refuses_what_the_kernel_does_not_implement():
    built = build_loop(_scenario("paper-case2b"))
    with pytest.raises(ValueError, match="observers"):
        lower(dataclasses.replace(built, observers=[object()]))
    with pytest.raises(ValueError, match="RedundancyController"):
        lower(dataclasses.replace(built, controller=object()))
    joint_task = RedundancyController(built.controller.config, [ConstantJointVelocity(np.zeros(6))])
    with pytest.raises(ValueError, match="constant-twist"):
        lower(dataclasses.replace(built, controller=joint_task))


def test_a_loop_setting_the_kernel_does_not_know_is_refused():
    """A field added to ServoLoop without a way to the kernel makes every lowering fail, never skipped."""

    @dataclasses.dataclass
    class LoopWithANewGuard(ServoLoop):
        max_jerk: float = 1.0

    built = build_loop(_scenario("paper-case2b"))
    values = {f.name: getattr(built, f.name) for f in dataclasses.fields(ServoLoop)}
    with pytest.raises(ValueError, match=r"ServoLoop\.max_jerk is not lowered"):
        lower(LoopWithANewGuard(**values))


def test_options_of_a_free_camera_run_agree_with_its_numpy_loop():
    """The switch and the guards set on the plain values, not only through a scenario."""
    run = free_camera_run(_scenario("paper-case2b"))
    for changes in (
        {"switch": "visp", "e0": 0.1, "e1": 0.7},
        {"law": Law.BLEND, "projector": Projector.CLASSIC, "max_command_angular_speed_rad_s": 0.05},
        {"max_command_linear_speed_mps": 0.2},
    ):
        variant = dataclasses.replace(run, **changes)
        reference = run_free_camera_numpy(variant)
        compiled = run_free_camera_compiled(variant)
        assert _outcome(compiled) == _outcome(reference), changes
        np.testing.assert_allclose(compiled.data, reference.data, rtol=0, atol=1e-9)
