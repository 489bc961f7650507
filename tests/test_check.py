"""`vsredund check`: a changed controller parameter fails on the right metric, an untouched scenario passes,
--update writes files that then pass (keeping hand-set tolerances), the reports parse and count right, bad
input exits 2; and the bundled scenarios match their golden files."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from vsredund import check as chk
from vsredund.cli import main
from vsredund.config import load_scenario, scenario_paths

BASE = "paper-case2b"  # free camera, 412 iterations, about 50 ms per run


def _copy(tmp_path: Path, *replacements: tuple[str, str], stem: str = "copy") -> Path:
    """The bundled BASE scenario with textual replacements, written to tmp_path/<stem>.toml."""
    text = scenario_paths()[BASE].read_text(encoding="utf-8")
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / f"{stem}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _golden_copy(tmp_path: Path, *names: str) -> Path:
    gdir = tmp_path / "golden"
    gdir.mkdir(exist_ok=True)
    for name in names:
        shutil.copy(chk.golden_dir() / f"{name}.json", gdir / f"{name}.json")
    return gdir


def _report(directory: Path) -> dict:
    return json.loads((directory / "check-report.json").read_text(encoding="utf-8"))


# --- (a) a changed parameter fails on the right metric; (b) untouched passes -------------------------------


@pytest.mark.parametrize(
    ("old", "new", "moved", "unmoved"),
    [
        ("gain = 0.5 ", "gain = 0.6 ", "iterations", "converged"),
        ("\ne1 = 0.3\n", "\ne1 = 0.25\n", "secondary_active_iterations", "iterations"),
    ],
    ids=["gain", "e1"],
)
def test_changed_controller_parameter_fails_on_that_metric(tmp_path, capsys, old, new, moved, unmoved):
    path = _copy(tmp_path, (old, new))  # keeps name = "paper-case2b": checked against tests/golden/paper-case2b.json
    assert main(["check", str(path), "--report", str(tmp_path / "rep")]) == 1
    out = capsys.readouterr().out
    assert f"REGRESSION {BASE}: {moved}: expected" in out
    assert "moved" in out
    (scenario,) = _report(tmp_path / "rep")["scenarios"]
    assert scenario["status"] == chk.FAIL
    assert moved in scenario["regressions"]
    assert unmoved not in scenario["regressions"]
    verdicts = {m["metric"]: m for m in scenario["metrics"]}
    assert verdicts[moved]["verdict"] == chk.REGRESSED
    assert verdicts[moved]["measured"] != verdicts[moved]["expected"].get("value")


def test_untouched_copy_and_bundled_name_pass(tmp_path, capsys):
    path = _copy(tmp_path)
    bundled = str(scenario_paths()["paper-case1c"])  # the same file by name and by path is checked once
    assert main(["check", str(path), "paper-case1c", bundled, "--report", str(tmp_path / "rep")]) == 0
    report = _report(tmp_path / "rep")
    assert report["ok"] and report["counts"][chk.PASS] == 2
    assert all(m["verdict"] in (chk.OK, chk.SKIPPED) for s in report["scenarios"] for m in s["metrics"])
    assert all(s["wall_time_s"] > 0 for s in report["scenarios"])
    captured = capsys.readouterr()
    assert "[2/2]" in captured.err  # progress on stderr
    for column in ("scenario", "metric", "expected", "measured", "verdict", "wall time"):
        assert column in captured.out


# --- (c) --update --------------------------------------------------------------------------------------------


def test_update_writes_a_golden_file_that_then_passes(tmp_path, capsys):
    path = _copy(
        tmp_path, ('name = "paper-case2b"', 'name = "tmp-check"'), ("max_iterations = 1500", "max_iterations = 300")
    )
    gdir = tmp_path / "golden"
    assert main(["check", str(path), "--golden", str(gdir)]) == 1  # no expectation yet
    assert "NO EXPECTATION tmp-check" in capsys.readouterr().out
    assert main(["check", str(path), "--golden", str(gdir), "--update"]) == 0
    golden = json.loads((gdir / "tmp-check.json").read_text(encoding="utf-8"))
    assert golden["scenario"] == "tmp-check" and golden["kind"] == chk.DETERMINISTIC
    m = golden["metrics"]
    assert m["converged"] == {"equals": False} and m["iterations"] == {"value": 300, "abs": 2}
    assert main(["check", str(path), "--golden", str(gdir)]) == 0


def test_update_keeps_hand_set_tolerances_and_replaces_violated_bounds(tmp_path, capsys):
    gdir = _golden_copy(tmp_path, BASE)
    gpath = gdir / f"{BASE}.json"
    golden = json.loads(gpath.read_text(encoding="utf-8"))
    golden["quick"] = True
    golden["metrics"]["iterations"] = {"value": 412, "abs": 7, "note": "hand-set"}
    golden["metrics"]["max_speed"] = {"min": 0.4, "max": 0.55}
    golden["metrics"]["min_joint_margin"] = {"min": 0.05}  # not produced by a free camera: skipped, kept
    gpath.write_text(chk.format_golden(golden), encoding="utf-8")

    path = _copy(tmp_path, ("gain = 0.5 ", "gain = 0.6 "))
    assert main(["check", str(path), "--golden", str(gdir), "--update"]) == 0
    out = capsys.readouterr().out
    assert "violates max 0.55" in out and "moved (golden updated) paper-case2b: iterations" in out
    new = json.loads(gpath.read_text(encoding="utf-8"))
    assert new["quick"] is True
    assert new["metrics"]["iterations"] == {"value": 342, "abs": 7, "note": "hand-set"}
    assert new["metrics"]["max_speed"] == {"min": 0.4}  # the violated bound went, the other stays
    assert new["metrics"]["min_joint_margin"] == {"min": 0.05}
    assert main(["check", str(path), "--golden", str(gdir)]) == 0
    assert main(["check", BASE, "--golden", str(gdir)]) == 1  # the original now regresses against it


# --- (d) reports ---------------------------------------------------------------------------------------------


def test_junit_xml_has_one_testcase_per_scenario_and_one_failure_per_regressed_metric(tmp_path):
    gdir = _golden_copy(tmp_path, BASE, "paper-case1c")
    changed = _copy(tmp_path, ("gain = 0.5 ", "gain = 0.6 "))
    unknown = _copy(tmp_path, ('name = "paper-case2b"', 'name = "tmp-new"'), stem="new")
    rep = tmp_path / "rep"
    assert main(["check", "paper-case1c", str(changed), str(unknown), "--golden", str(gdir), "--report", str(rep)]) == 1

    report = _report(rep)
    by_name = {s["name"]: s for s in report["scenarios"]}
    assert [by_name[n]["status"] for n in ("paper-case1c", BASE, "tmp-new")] == [chk.PASS, chk.FAIL, chk.NO_EXPECTATION]
    regressed = by_name[BASE]["regressions"]
    assert len(regressed) >= 2  # iterations, secondary_active_iterations, max_speed

    root = ET.parse(rep / "check-report.xml").getroot()
    (suite,) = root.iter("testsuite")
    assert suite.get("tests") == "3" and suite.get("failures") == "2" and suite.get("errors") == "0"
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    assert set(cases) == {"paper-case1c", BASE, "tmp-new"}
    assert cases["paper-case1c"].find("failure") is None
    failures = cases[BASE].findall("failure")
    assert len(failures) == len(regressed)
    assert [f.get("message", "").split(":")[0] for f in failures] == regressed
    assert all("moved" in f.get("message", "") for f in failures)
    assert [f.get("type") for f in cases["tmp-new"].findall("failure")] == ["no-expectation"]
    assert sum(len(c.findall("failure")) for c in cases.values()) == len(regressed) + 1
    assert all(float(c.get("time", "x")) > 0 for c in cases.values())


def test_a_crashing_run_is_an_error_not_an_abort(tmp_path, monkeypatch, capsys):
    import vsredund.build

    real = vsredund.build.build_loop

    def build(scenario):
        if scenario.name == "paper-case1c":
            raise RuntimeError("simulator exploded")
        return real(scenario)

    monkeypatch.setattr(vsredund.build, "build_loop", build)
    rep = tmp_path / "rep"
    assert main(["check", "paper-case1c", BASE, "--report", str(rep), "--update", "--golden", str(tmp_path / "g")]) == 1
    assert "ERROR paper-case1c: the run failed: RuntimeError: simulator exploded" in capsys.readouterr().out
    assert not (tmp_path / "g" / "paper-case1c.json").exists() and (tmp_path / "g" / f"{BASE}.json").exists()
    suite = ET.parse(rep / "check-report.xml").getroot().find("testsuite")
    assert suite is not None and suite.get("errors") == "1" and suite.get("failures") == "0"
    assert [s["status"] for s in _report(rep)["scenarios"]] == [chk.ERROR, chk.PASS]


def test_parallel_jobs_give_the_same_verdicts():
    targets = chk.select_targets([BASE, "paper-case1c"])
    serial = chk.check(targets, jobs=1)
    parallel = chk.check(targets, jobs=2)
    assert [s.status for s in serial.scenarios] == [s.status for s in parallel.scenarios] == [chk.PASS, chk.PASS]
    assert [[r.value for r in s.results] for s in serial.scenarios] == [
        [r.value for r in s.results] for s in parallel.scenarios
    ]


# --- (e) bad input -------------------------------------------------------------------------------------------


def test_bad_input_exits_2_before_running(tmp_path, capsys):
    assert main(["check", "no-such-scenario"]) == 2
    assert "unknown scenario 'no-such-scenario'" in capsys.readouterr().err
    assert main(["check", str(tmp_path / "missing.toml")]) == 2
    # two different files with the same name would share one golden file
    assert main(["check", BASE, str(_copy(tmp_path, ("gain = 0.5 ", "gain = 0.6 ")))]) == 2
    assert "two scenarios are named" in capsys.readouterr().err
    gdir = tmp_path / "golden"
    gdir.mkdir()
    (gdir / f"{BASE}.json").write_text('{"metrics": {"iterations": {"value": 412, "tol": 2}}}', encoding="utf-8")
    assert main(["check", BASE, "--golden", str(gdir)]) == 2
    assert "'iterations': unknown key(s) tol" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["check", "--jobs", "0"])
    assert exc.value.code == 2


# --- the comparison rules ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("spec", "measured", "verdict"),
    [
        ({"equals": True}, True, chk.OK),
        ({"equals": True}, 1, chk.REGRESSED),  # a bool is not a number here
        ({"equals": []}, ["stopped: joint limit"], chk.REGRESSED),
        ({"value": 412, "abs": 2}, 414, chk.OK),
        ({"value": 412, "abs": 2}, 415, chk.REGRESSED),
        ({"value": 100.0, "rel": 0.01}, 100.9, chk.OK),
        ({"value": 100.0, "rel": 0.01, "abs": 2.0}, 101.5, chk.OK),
        ({"value": 100.0, "rel": 0.01}, 101.5, chk.REGRESSED),
        ({"max": 1e-4}, 9.9e-5, chk.OK),
        ({"max": 1e-4}, 1.1e-4, chk.REGRESSED),
        ({"min": 0.05}, 0.04, chk.REGRESSED),
        ({"value": 0.3, "abs": 0.1, "min": 0.25}, 0.22, chk.REGRESSED),
        ({"value": 1.0, "abs": 0.1}, float("nan"), chk.REGRESSED),
        ({"value": 1.0, "abs": 0.1}, "fast", chk.REGRESSED),
        ({"ignore": True}, 123, chk.IGNORED),
    ],
)
def test_compare_metric(spec, measured, verdict):
    assert chk.compare_metric("m", spec, measured).verdict == verdict


def test_absent_metrics_are_skipped_and_unlisted_ones_are_new():
    golden = {"metrics": {"converged": {"equals": True}, "min_joint_margin": {"min": 0.05}}}
    results = {r.metric: r for r in chk.compare(golden, {"converged": True, "iterations": 3})}
    assert results["min_joint_margin"].verdict == chk.SKIPPED
    assert results["iterations"].verdict == chk.NEW
    assert not any(r.regressed for r in results.values())


def test_object_metrics_are_checked_key_by_key():
    flat = chk.flatten_metrics({"converged": True, "detection_error_px": {"mean": 0.08, "max": 0.26}, "events": []})
    assert flat == {"converged": True, "detection_error_px.mean": 0.08, "detection_error_px.max": 0.26, "events": []}
    golden, _ = chk.updated_golden(None, "x", "panda", chk.RENDERED, flat, tolerance=1e-3)
    assert golden["metrics"]["detection_error_px.max"] == {"max": 0.52}
    results = {r.metric: r.verdict for r in chk.compare(golden, {**flat, "detection_error_px.max": 0.6})}
    assert results["detection_error_px.max"] == chk.REGRESSED and results["detection_error_px.mean"] == chk.OK


def test_rendered_defaults_are_looser_than_deterministic_ones():
    kw = {"converged": True, "tolerance": 1e-4}
    det = chk.default_spec("iterations", 400, chk.DETERMINISTIC, **kw)
    ren = chk.default_spec("iterations", 400, chk.RENDERED, **kw)
    assert det["abs"] < ren["abs"]
    assert chk.default_spec("detection_error_px", 0.12, chk.RENDERED, **kw) == {"max": 0.24}
    assert chk.default_spec("final_error_norm", 9e-5, chk.RENDERED, **kw) == {"max": 1e-4}
    assert chk.default_spec("final_error_norm", 3e-3, chk.DETERMINISTIC, converged=False, tolerance=1e-4) == {
        "value": 0.003,
        "rel": 0.001,
    }
    assert chk.default_spec("max_angular_speed", 4e-15, chk.DETERMINISTIC, **kw) == {"value": 4e-15, "abs": 1e-9}


# --- the bundled scenarios -----------------------------------------------------------------------------------


def test_every_bundled_scenario_has_a_valid_golden_file():
    missing = [t.name for t in chk.select_targets([]) if t.golden is None]
    assert not missing, f"no tests/golden/<name>.json for {missing}: run `vsredund check NAME --update` and review it"
    stray = {p.stem for p in chk.golden_dir().glob("*.json")} - set(scenario_paths())
    assert not stray, f"golden files without a bundled scenario: {sorted(stray)}"


def test_quick_subset_matches_golden():
    """The regression check itself, in CI: every free-camera scenario plus those marked "quick"."""
    targets = chk.select_targets([], quick=True)
    free = {n for n, p in scenario_paths().items() if load_scenario(p).plant == "free-camera"}
    assert free and {t.name for t in targets} >= free
    report = chk.check(targets)
    problems = [f"{s.name}: {s.status} {s.error or ''}" for s in report.scenarios if s.status == chk.ERROR]
    problems += [f"{s.name}: {r.message()}" for s in report.scenarios for r in s.regressions]
    assert report.ok, "\n".join(problems)
