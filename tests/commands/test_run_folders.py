"""A run's output folder: it never shadows the scenario it is named after, and it holds one run's files only."""

from __future__ import annotations

import json

import numpy as np
import pytest

import vsredund
import vsredund.errors
from vsredund.cli import main
from vsredund.metrics import compute_metrics


def test_an_output_folder_named_like_the_scenario_does_not_shadow_it(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for _ in range(2):  # the second time, ./paper-case2b is a folder: the bundled name still wins
        assert main(["run", "paper-case2b", "--out", "paper-case2b"]) == 0
        assert capsys.readouterr().out.startswith("paper-case2b: converged")
    assert vsredund.run("paper-case2b").status is vsredund.Status.CONVERGED  # from the same working directory
    assert vsredund.load("paper-case2b").path.suffix == ".toml"


def test_a_folder_is_not_a_scenario_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine").mkdir()
    assert main(["run", "mine"]) == 2
    assert capsys.readouterr().err == (
        "vsredund: error: mine: is a folder, not a scenario file (a .toml file or a bundled name)\n"
    )
    assert main(["run", "sub/paper-case2b"]) == 2  # a path, not a name: no bundled fallback
    assert capsys.readouterr().err == "vsredund: error: sub/paper-case2b: no such scenario file\n"


def test_a_run_into_an_earlier_runs_folder_leaves_no_stale_file(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "paper-case1c", "--out", str(out), "--plot"]) == 0
    (out / "notes.txt").write_text("mine\n")  # not vsredund's: left alone
    assert sorted(p.name for p in out.iterdir()) == ["figure.png", "metrics.json", "notes.txt", "trajectory.csv"]
    assert main(["run", "paper-case2b", "--out", str(out)]) == 0  # another scenario, no --plot
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "notes.txt", "trajectory.csv"]
    assert json.loads((out / "metrics.json").read_text())["provenance"]["config"]["name"] == "paper-case2b"
    assert (out / "notes.txt").read_text() == "mine\n"
    capsys.readouterr()


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_the_python_api_clears_the_folder_too(tmp_path, engine):
    out = tmp_path / "out"
    out.mkdir()
    (out / "figure.png").write_bytes(b"an earlier run's figure")
    (out / "metrics.json").write_text("{}")  # what makes the folder an earlier run's
    result = vsredund.run("paper-case1c", engine=engine, out=out)
    assert not (out / "figure.png").exists()  # gone before the run: an interrupted run mixes no two runs
    assert not (out / "metrics.json").exists()
    result.write(out)
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "trajectory.csv"]


# A free camera; an arm with joint limits and an activation band; an arm run that stops safely
REOPENED = ["paper-case2b", "ur5-jointlimit-large", "ur5-jointlimit-stop"]


def _assert_same_result(loaded: vsredund.Result, ran: vsredund.Result) -> None:
    assert loaded.metrics == ran.metrics
    assert loaded.provenance == ran.provenance
    assert loaded.scenario == ran.scenario
    assert (loaded.status, loaded.stop_reason) == (ran.status, ran.stop_reason)
    a, b = loaded.trajectory, ran.trajectory
    assert a.columns == b.columns
    # trajectory.csv holds repr(float), which parses back to the same float64: equal to the last bit
    assert a.data.dtype == np.float64 and np.array_equal(a.data, b.data, equal_nan=True)
    assert np.array_equal(a.s_star, b.s_star)
    assert (a.dt_s, a.has_secondary, a.converged, a.stop_reason, a.events, a.band_rho, a.interrupted) == (
        b.dt_s,
        b.has_secondary,
        b.converged,
        b.stop_reason,
        b.events,
        b.band_rho,
        b.interrupted,
    )
    assert dict(a.extra_metrics) == dict(b.extra_metrics)
    if b.joints is None:
        assert a.joints is None
    else:
        assert a.joints is not None and a.joints.names == b.joints.names
        for field in ("q_min_rad", "q_max_rad", "qdot_max_rad_s"):
            assert np.array_equal(getattr(a.joints, field), getattr(b.joints, field))
    # derived, not copied: the metrics recomputed from the reopened rows are the recorded ones
    assert compute_metrics(a) == loaded.metrics


@pytest.mark.parametrize("name", REOPENED)
def test_load_result_gives_back_the_result_a_run_returns(tmp_path, name):
    ran = vsredund.run(name)
    ran.write(tmp_path / "out")
    _assert_same_result(vsredund.load_result(tmp_path / "out"), ran)


def test_a_streamed_cli_run_reopens_as_the_in_memory_run(tmp_path, capsys):
    assert main(["run", "ur5-jointlimit-stop", "--out", str(tmp_path / "out")]) == 1  # a safe stop
    capsys.readouterr()
    _assert_same_result(vsredund.load_result(tmp_path / "out"), vsredund.run("ur5-jointlimit-stop"))


def _table(capsys: pytest.CaptureFixture[str], argv: list[str], code: int) -> str:
    assert main(argv) == code
    return capsys.readouterr().out


def test_compare_and_figure_read_saved_folders_as_they_run_names(tmp_path, monkeypatch, capsys):
    names = ["paper-case2b", "ur5-jointlimit-stop"]
    folders = [str(tmp_path / n) for n in names]
    for name, folder in zip(names, folders, strict=True):
        main(["run", name, "--out", folder])
    capsys.readouterr()
    assert _table(capsys, ["compare", *folders], 1) == _table(capsys, ["compare", *names], 1)

    import vsredund.record.joint_plots
    import vsredund.record.plots

    drawn: dict[str, list] = {}

    def keep(what: str):
        def plot(runs, path, *rest):
            drawn.setdefault(what, []).append(list(runs))
            return path

        return plot

    monkeypatch.setattr(vsredund.record.plots, "plot_run", keep("figure"))
    monkeypatch.setattr(vsredund.record.joint_plots, "plot_joint_limits", keep("joints"))
    for refs in (names, folders):
        main(["figure", *refs, "--out", str(tmp_path / "f.png")])
        main(["compare", *refs, "--plot", str(tmp_path / "j.png")])
    printed = capsys.readouterr().out
    assert f"paper-case2b: converged after 412 iterations read from {folders[0]}" in printed
    for what in ("figure", "joints"):
        from_names, from_folders = drawn[what]
        assert [n for n, _ in from_folders] == [n for n, _ in from_names] == names
        for (_, a), (_, b) in zip(from_folders, from_names, strict=True):
            assert a.columns == b.columns and np.array_equal(a.data, b.data, equal_nan=True)
            assert np.array_equal(a.s_star, b.s_star) and (a.joints is None) == (b.joints is None)
            assert (a.converged, a.stop_reason) == (b.converged, b.stop_reason)


def test_a_folder_that_is_not_a_run_is_refused_in_one_line(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["compare", str(empty)]) == 2
    assert capsys.readouterr().err == (
        f"vsredund: error: {empty}: not a run folder, it has no metrics.json "
        f"(`vsredund run NAME --out {empty}` writes one)\n"
    )
    old = tmp_path / "old"
    old.mkdir()
    (old / "metrics.json").write_text('{"converged": true}')
    (old / "trajectory.csv").write_text("iteration\n")
    assert main(["figure", str(old), "--out", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vsredund: error: {old / 'metrics.json'}: no 'trajectory_info' key") and err.count("\n") == 1
    assert not (tmp_path / "f.png").exists()
    with pytest.raises(vsredund.errors.VsredundError, match="no such folder"):
        vsredund.load_result(tmp_path / "missing")


NAMELESS = """plant = "free-camera"
max_iterations = 50
[camera]
start = [-0.1, 0.1, 1.0, 0, 0, 0]
goal  = [0.0, 0.0, 0.5, 0, 0, 0]
"""


@pytest.mark.parametrize(("name_line", "expected"), [("", "other"), ('name = "zz"\n', "zz")])
def test_one_name_everywhere_the_key_else_the_file_stem(tmp_path, monkeypatch, capsys, name_line, expected):
    path = tmp_path / "other.toml"
    path.write_text(name_line + NAMELESS)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 1  # 50 iterations: not converged
    assert capsys.readouterr().out.startswith(f"{expected}: not converged after 50 iterations")
    assert json.loads((out / "metrics.json").read_text())["provenance"]["config"]["name"] == expected
    assert vsredund.load_result(out).scenario.name == expected
    assert _table(capsys, ["compare", str(path)], 1).splitlines()[0].split() == ["metric", expected]
    from vsredund import check as chk

    assert [t.name for t in chk.select_targets([str(path)], golden=tmp_path)] == [expected]
    assert (chk.select_targets([str(path)], golden=tmp_path)[0].golden_path) == tmp_path / f"{expected}.json"


def test_a_scenario_built_in_code_must_be_named():
    from vsredund.config import ConfigError, Scenario

    with pytest.raises(ConfigError, match="name is required for a scenario not read from a file"):
        Scenario.from_mapping({"plant": "free-camera", "camera": {"start": [0, 0, 1, 0, 0, 0]}})


def test_the_bundled_scenarios_are_named_by_their_files_and_so_are_their_golden_files():
    from vsredund.check import golden_dir, load_golden
    from vsredund.config import load_scenario, scenario_paths

    for stem, path in scenario_paths().items():
        assert load_scenario(path).name == stem
        golden = golden_dir() / f"{stem}.json"
        assert load_golden(golden, stem) is not None, golden  # resolves, and its "scenario" key is the name


def test_a_folder_that_holds_no_earlier_run_keeps_its_files(tmp_path, capsys):
    # no metrics.json: the figure.png there is not an earlier run's, and a run without --plot leaves it alone
    (tmp_path / "figure.png").write_bytes(b"my own figure")
    assert main(["run", "paper-case1c", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert (tmp_path / "figure.png").read_bytes() == b"my own figure"
    assert (tmp_path / "metrics.json").is_file() and (tmp_path / "trajectory.csv").is_file()
