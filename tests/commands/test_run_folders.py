"""A run's output folder: it never shadows the scenario it is named after, and it holds one run's files only."""

from __future__ import annotations

import json

import pytest

import vsredund
from vsredund.cli import main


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
    result = vsredund.run("paper-case1c", engine=engine, out=out)
    assert not (out / "figure.png").exists()  # gone before the run: an interrupted run mixes no two runs
    result.write(out)
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "trajectory.csv"]
