"""--update: new metrics get the default spec, measured values replace the old ones, hand-set tolerances
stay, violated bounds go, metrics the run no longer produces are dropped; every change is warned about."""

from __future__ import annotations

import json

from check_helpers import BASE, copy_scenario, golden_copy

from vsredund import check as chk
from vsredund.build import build_loop
from vsredund.cli import main
from vsredund.config import load_scenario
from vsredund.metrics import compute_metrics


def _update(old, metrics):
    return chk.updated_golden(old, "x", "free-camera", chk.DETERMINISTIC, metrics, tolerance=1e-4)


def test_a_first_update_writes_the_default_specs():
    golden, warnings = _update(None, {"converged": True, "iterations": 412, "events": []})
    assert golden == {
        "scenario": "x",
        "plant": "free-camera",
        "kind": chk.DETERMINISTIC,
        "metrics": {"converged": {"equals": True}, "iterations": {"value": 412, "abs": 2}, "events": {"equals": []}},
    }
    assert warnings == []


def test_hand_set_tolerances_notes_and_file_keys_are_kept():
    old = {
        "scenario": "x",
        "quick": True,
        "note": "reviewed",
        "metrics": {
            "iterations": {"value": 412, "abs": 7, "note": "hand-set"},
            "max_speed": {"value": 0.5, "rel": 0.01},
            "stop_reason": {"equals": None},
            "noisy": {"ignore": True, "note": "why"},
        },
    }
    metrics = {"iterations": 342, "max_speed": 0.6189104, "stop_reason": "diverged", "noisy": 3}
    golden, warnings = _update(old, metrics)
    assert golden["quick"] is True and golden["note"] == "reviewed"
    assert golden["metrics"] == {
        "iterations": {"value": 342, "abs": 7, "note": "hand-set"},
        "max_speed": {"value": 0.61891, "rel": 0.01},  # six significant digits
        "stop_reason": {"equals": "diverged"},
        "noisy": {"ignore": True, "note": "why"},
    }
    assert warnings == []


def test_a_violated_bound_is_replaced_with_a_warning():
    old = {"metrics": {"max_speed": {"min": 0.4, "max": 0.55}, "margin": {"min": 0.5, "note": "n"}}}
    golden, warnings = _update(old, {"max_speed": 0.6, "margin": 0.2})
    assert golden["metrics"]["max_speed"] == {"min": 0.4}  # the violated bound went, the other stays
    # no bound left: the default spec (deterministic float: ±0.1 %), the note kept
    assert golden["metrics"]["margin"] == {"value": 0.2, "rel": 0.001, "note": "n"}
    assert warnings == ["x: max_speed = 0.6 violates max 0.55: replaced", "x: margin = 0.2 violates min 0.5: replaced"]


def test_a_metric_the_run_no_longer_produces_is_dropped_with_a_warning():
    # The check counts a missing metric as a regression, so keeping it would leave an updated file failing.
    old = {"metrics": {"converged": {"equals": True}, "min_joint_margin": {"min": 0.05}}}
    golden, warnings = _update(old, {"converged": True})
    assert list(golden["metrics"]) == ["converged"]
    assert warnings == ["x: min_joint_margin is no longer produced by the run: removed from the golden file"]


def test_a_metric_that_stopped_being_a_number_gets_the_default_spec():
    golden, warnings = _update(
        {"metrics": {"final_error_norm": {"value": 1.0, "rel": 0.1}}}, {"final_error_norm": None}
    )
    assert golden["metrics"]["final_error_norm"] == {"equals": None}
    assert warnings == ["x: final_error_norm is now null, not a number: spec replaced by the default"]


def test_update_writes_a_golden_file_that_then_passes(tmp_path, capsys):
    path = copy_scenario(
        tmp_path,
        ('name = "paper-case2b"', 'name = "tmp-check"'),
        ("max_iterations = 1500", "max_iterations = 300"),
        stem="tmp-check",
    )
    gdir = tmp_path / "golden"
    assert main(["check", str(path), "--golden", str(gdir)]) == 1  # no expectation yet
    assert "NO EXPECTATION tmp-check" in capsys.readouterr().out
    assert main(["check", str(path), "--golden", str(gdir), "--update"]) == 0
    golden = json.loads((gdir / "tmp-check.json").read_text(encoding="utf-8"))
    assert golden["scenario"] == "tmp-check" and golden["kind"] == chk.DETERMINISTIC
    # 412 iterations needed (the bundled golden), 300 allowed: the run stops unconverged after 300
    assert golden["metrics"]["converged"] == {"equals": False}
    assert golden["metrics"]["iterations"] == {"value": 300, "abs": 2}
    assert main(["check", str(path), "--golden", str(gdir)]) == 0
    # the written file is an expectation, not a copy of any run: the same scenario with its gain 0.5 -> 0.55
    # (a different error at iteration 300) must fail against it
    gain = path.read_text(encoding="utf-8").replace("gain = 0.5 ", "gain = 0.55 ", 1)
    assert gain != path.read_text(encoding="utf-8")
    path.write_text(gain, encoding="utf-8")
    assert main(["check", str(path), "--golden", str(gdir)]) == 1
    assert "REGRESSION tmp-check: " in capsys.readouterr().out


def test_update_through_the_cli_keeps_hand_set_tolerances(tmp_path, capsys):
    gdir = golden_copy(tmp_path, BASE)
    gpath = gdir / f"{BASE}.json"
    golden = json.loads(gpath.read_text(encoding="utf-8"))
    golden["metrics"]["iterations"] = {"value": 412, "abs": 7, "note": "hand-set"}
    golden["metrics"]["min_joint_margin"] = {"min": 0.05}  # not produced by a free camera
    gpath.write_text(chk.format_golden(golden), encoding="utf-8")

    path = copy_scenario(tmp_path, ("gain = 0.5 ", "gain = 0.6 "))
    expected_iterations = compute_metrics(build_loop(load_scenario(path)).run())["iterations"]
    assert main(["check", str(path), "--golden", str(gdir), "--update"]) == 0
    out = capsys.readouterr().out
    assert "moved (golden updated) paper-case2b: iterations" in out
    assert "min_joint_margin is no longer produced by the run" in out
    new = json.loads(gpath.read_text(encoding="utf-8"))
    assert new["metrics"]["iterations"] == {"value": expected_iterations, "abs": 7, "note": "hand-set"}
    assert "min_joint_margin" not in new["metrics"]
    assert main(["check", BASE, "--golden", str(gdir)]) == 1  # the original now regresses against it


# --- written against surviving mutants of check/update.py (tests/MUTATION.md) -------------------------------


def test_a_converged_run_bounds_its_final_error_by_the_scenario_tolerance_and_kind_picks_the_tolerances():
    # Kills: `converged` not read from the metrics (or read from another key), not handed to default_spec,
    # and the kind not handed on (a rendered run's iterations get ±max(10, 5 %), a deterministic one ±2).
    metrics = {"converged": True, "iterations": 100, "final_error_norm": 3e-5}
    golden, _ = chk.updated_golden(None, "x", "free-camera", chk.RENDERED, metrics, tolerance=1e-4)
    assert golden["metrics"]["final_error_norm"] == {"max": 1e-4}
    assert golden["metrics"]["iterations"] == {"value": 100, "abs": 10}
    golden, _ = _update(None, {**metrics, "converged": False})
    assert golden["metrics"]["final_error_norm"] == {"value": 3e-5, "rel": 1e-3}


def test_the_file_is_named_after_the_run_not_after_the_old_file():
    # Kills: the old file's scenario / plant / kind copied over the new ones.
    old = {"scenario": "old", "plant": "ur5", "kind": chk.RENDERED, "metrics": {}}
    golden, _ = _update(old, {"converged": True})
    assert (golden["scenario"], golden["plant"], golden["kind"]) == ("x", "free-camera", chk.DETERMINISTIC)


def test_an_integer_count_stays_an_integer_and_bounds_are_inclusive():
    old = {"iterations": {"value": 400, "abs": 2}, "m": {"min": 0.5}, "n": {"max": 1.0, "note": "hand-set"}}
    golden, warnings = _update({"metrics": old}, {"iterations": 412, "m": 0.5, "n": 1.0})
    # Kills: an int rounded through sig() to 412.0 (the file would then say 412.0).
    assert type(golden["metrics"]["iterations"]["value"]) is int
    # a value exactly at its bound keeps it, and a max-only spec stays as it was. Kills: `>=` → `>` for min,
    # `<=` → `<` for max, "max" misspelt in the test for a remaining value/min/max.
    assert golden["metrics"]["m"] == {"min": 0.5} and golden["metrics"]["n"] == {"max": 1.0, "note": "hand-set"}
    assert warnings == []


def test_a_metric_that_is_no_longer_a_number_is_warned_with_its_new_value():
    golden, warnings = _update({"metrics": {"m": {"value": 1.0, "rel": 0.1}}}, {"m": "fast"})
    assert warnings == ['x: m is now "fast", not a number: spec replaced by the default']
    assert golden["metrics"]["m"] == {"equals": "fast"}
