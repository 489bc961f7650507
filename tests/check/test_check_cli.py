"""`vsredund check` on the command line: a changed parameter fails on the right metric, an untouched
scenario passes with one line per scenario, a failure suggests a command that works, a renamed metric fails,
a crash is an error, bad input exits 2."""

from __future__ import annotations

import json
import re
import shlex
import warnings

import pytest
from check_helpers import BASE, copy_scenario, golden_copy, read_report

from vsredund import check as chk
from vsredund.cli import main
from vsredund.config import scenario_paths


def _suggested(out: str) -> list[str]:
    """The arguments of the first `vsredund check ... --update` command the output suggests."""
    (cmd,) = re.findall(r"`(vsredund check [^`]*--update)`", out)[:1]
    words = shlex.split(cmd)
    assert words[:1] == ["vsredund"]
    return words[1:]


@pytest.mark.parametrize(
    ("old", "new", "moved", "unmoved"),
    [
        # a higher gain converges faster: fewer iterations; it still converges
        ("gain = 0.5 ", "gain = 0.6 ", "iterations", "converged"),
        # a lower e1 (the end of the switching band) changes when the secondary task is active
        ("\ne1 = 0.3\n", "\ne1 = 0.25\n", "secondary_active_iterations", "converged"),
    ],
    ids=["gain", "e1"],
)
def test_changed_controller_parameter_fails_on_that_metric(tmp_path, capsys, old, new, moved, unmoved):
    path = copy_scenario(tmp_path, (old, new))  # stem paper-case2b: checked against its golden file
    assert main(["check", str(path), "--report", str(tmp_path / "rep")]) == 1
    out = capsys.readouterr().out
    assert f"REGRESSION {BASE}: {moved}: expected" in out
    (scenario,) = read_report(tmp_path / "rep")["scenarios"]
    assert scenario["status"] == chk.FAIL
    assert moved in scenario["regressions"] and unmoved not in scenario["regressions"]
    verdicts = {m["metric"]: m for m in scenario["metrics"]}
    assert verdicts[moved]["verdict"] == chk.REGRESSED
    assert verdicts[moved]["measured"] != verdicts[moved]["expected"]["value"]


def test_a_passing_check_prints_one_line_per_scenario(tmp_path, capsys):
    path = copy_scenario(tmp_path)
    bundled = str(scenario_paths()["paper-case1c"])  # the same file by name and by path is checked once
    assert main(["check", str(path), "paper-case1c", bundled]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3, lines  # two scenarios and the totals, no table
    assert re.fullmatch(rf"\[1/2\] {BASE}: pass in [0-9.]+ s", lines[0])
    assert re.fullmatch(r"\[2/2\] paper-case1c: pass in [0-9.]+ s", lines[1])
    assert lines[2].startswith("2 scenario(s): 2 passed, 0 regressed, 0 without expectation, 0 failed to run")


def test_verbose_prints_every_metric_and_the_summary(capsys):
    assert main(["check", BASE, "-v"]) == 0
    out = capsys.readouterr().out
    golden = chk.load_golden(chk.golden_dir() / f"{BASE}.json", BASE)
    assert golden is not None
    for metric in golden["metrics"]:
        assert re.search(rf"^{BASE}\s+{re.escape(metric)}\s.*\sok$", out, re.MULTILINE), metric
    for column in ("scenario", "metric", "expected", "measured", "verdict", "plant", "kind", "wall time [s]"):
        assert column in out


def test_a_users_own_scenario_is_suggested_by_path_and_the_suggestion_works(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    copy_scenario(tmp_path, ('name = "paper-case2b"', 'name = "my-free"'), stem="my-free")
    assert main(["check", "my-free.toml", "--golden", "golden"]) == 1
    out = capsys.readouterr().out
    # not `vsredund check my-free --update`: "my-free" is not a bundled name and would be refused
    assert "`vsredund check my-free.toml --golden golden --update`" in out
    assert main(_suggested(out)) == 0
    assert (tmp_path / "golden" / "my-free.json").exists()
    capsys.readouterr()
    assert main(["check", "my-free.toml", "--golden", "golden"]) == 0


def test_a_bundled_regression_is_suggested_by_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    gdir = golden_copy(tmp_path, BASE)
    golden = json.loads((gdir / f"{BASE}.json").read_text(encoding="utf-8"))
    golden["metrics"]["iterations"] = {"value": 400, "abs": 2}  # the run takes 412
    (gdir / f"{BASE}.json").write_text(chk.format_golden(golden), encoding="utf-8")
    assert main(["check", BASE, "--golden", "golden"]) == 1
    out = capsys.readouterr().out
    assert f"REGRESSION {BASE}: iterations: expected 400 ± 2, measured 412: moved +12, allowed ± 2" in out
    assert re.search(rf"^{BASE}\s+iterations\s+400 ± 2\s+412\s+REGRESSED$", out, re.MULTILINE)  # failure details
    assert f"`vsredund check {BASE} --golden golden --update`" in out
    assert main(_suggested(out)) == 0
    capsys.readouterr()
    assert main(["check", BASE, "--golden", "golden"]) == 0


def test_a_renamed_metric_fails_the_check_and_the_new_name_is_reported(monkeypatch, capsys):
    # The leak issue 14 found: renaming min_joint_margin passed `check` (the old name was "skipped").
    import vsredund.metrics

    real = vsredund.metrics.compute_metrics

    def renamed(traj):
        metrics = dict(real(traj))
        metrics["min_joint_margin_rad"] = metrics.pop("min_joint_margin")
        return metrics

    monkeypatch.setattr(vsredund.metrics, "compute_metrics", renamed)
    assert main(["check", "ur5-jointlimit-classic"]) == 1
    out = capsys.readouterr().out
    assert "REGRESSION ur5-jointlimit-classic: min_joint_margin: expected" in out
    assert "missing from the run" in out
    assert "1 metric(s) not in the golden file (min_joint_margin_rad)" in out


def test_a_new_metric_is_reported_but_does_not_fail(monkeypatch, capsys):
    import vsredund.metrics

    real = vsredund.metrics.compute_metrics
    monkeypatch.setattr(vsredund.metrics, "compute_metrics", lambda traj: {**real(traj), "extra_metric": 1.5})
    assert main(["check", BASE]) == 0
    assert "1 metric(s) not in the golden file (extra_metric)" in capsys.readouterr().out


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
    out = capsys.readouterr().out
    assert "ERROR paper-case1c: the run failed: RuntimeError: simulator exploded" in out
    assert "reproduce: `vsredund run paper-case1c`" in out
    assert not (tmp_path / "g" / "paper-case1c.json").exists() and (tmp_path / "g" / f"{BASE}.json").exists()
    assert [s["status"] for s in read_report(rep)["scenarios"]] == [chk.ERROR, chk.PASS]


def test_bad_input_exits_2_before_running(tmp_path, capsys):
    assert main(["check", "no-such-scenario"]) == 2
    assert "unknown scenario 'no-such-scenario'" in capsys.readouterr().err
    assert main(["check", str(tmp_path / "missing.toml")]) == 2
    # two different files with the same stem would share one golden file
    assert main(["check", BASE, str(copy_scenario(tmp_path, ("gain = 0.5 ", "gain = 0.6 ")))]) == 2
    assert "two scenario files are called 'paper-case2b'" in capsys.readouterr().err
    gdir = tmp_path / "golden"
    gdir.mkdir()
    (gdir / f"{BASE}.json").write_text('{"metrics": {"iterations": {"value": 412, "tol": 2}}}', encoding="utf-8")
    assert main(["check", BASE, "--golden", str(gdir)]) == 2
    assert "'iterations': unknown key(s) tol" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["check", "--jobs", "0"])
    assert exc.value.code == 2


def test_a_golden_file_of_vsredund_0_1_passes_with_one_warning_line_and_update_renames_it(tmp_path, capsys):
    gdir = golden_copy(tmp_path, BASE)
    path = gdir / f"{BASE}.json"
    text = path.read_text(encoding="utf-8")
    assert '"realised_g_fraction"' in text
    path.write_text(text.replace('"realised_g_fraction"', '"realised_secondary_fraction"'), encoding="utf-8")
    shown_by = warnings.showwarning
    assert main(["check", BASE, "--golden", str(gdir)]) == 0
    assert warnings.showwarning is shown_by  # main's one-line display ends with it
    err = capsys.readouterr().err.splitlines()
    warning = [line for line in err if "warning" in line]
    assert warning == [
        f"vsredund: warning: {path}: metric names of vsredund 0.1.0 compared under today's names "
        "(realised_secondary_fraction → realised_g_fraction); `vsredund check --update` rewrites the file: "
        "this reading goes in the next release"
    ]
    assert main(["check", BASE, "--golden", str(gdir), "--update"]) == 0
    assert path.read_text(encoding="utf-8") == text  # the bundled file again, byte for byte
