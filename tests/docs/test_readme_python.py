"""The README's "Python API" section, run as written (tests/docs/readme_examples.py says how), and the
behaviours it promises. The README's former examples of your own parts (secondary task, feature task,
controller, named in a file) are the tutorials of the docs site now, run by tests/docs/test_tutorials.py."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from readme_examples import python_api_blocks, run_blocks

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_python_api_section_runs(tmp_path, monkeypatch):
    blocks = python_api_blocks(README.read_text(encoding="utf-8"))
    assert blocks, "the README's Python API section lost its example"
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    run_blocks(blocks, tmp_path, {"__name__": "readme"})
    sys.modules.pop("my_parts", None)


def test_a_bad_value_in_code_gets_the_message_a_file_gets(tmp_path):
    import vsredund
    from vsredund.errors import ScenarioError

    case = vsredund.load("paper-case2b")
    with pytest.raises(ScenarioError) as in_code:
        case.with_(controller={"gain": -1.0})
    text = case.path.read_text(encoding="utf-8").replace("gain = 0.5", "gain = -1.0")
    assert "gain = -1.0" in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as in_file:
        vsredund.load(bad)
    assert str(in_code.value) == "[controller] gain must be > 0, got -1.0"
    assert str(in_file.value) == f"{bad}: {in_code.value}"


def test_validation_cannot_be_bypassed():
    import dataclasses

    import vsredund
    from vsredund.config import CameraConfig, ControllerConfig, Scenario
    from vsredund.errors import ScenarioError

    case = vsredund.load("paper-case2b")
    with pytest.raises(ScenarioError, match=r"^dt must satisfy 0.0001 <= dt <= 1, got -1.0$"):
        dataclasses.replace(case, dt_s=-1.0)
    with pytest.raises(ScenarioError, match=r"^\[controller\] e0 must be < e1"):
        dataclasses.replace(case.controller, e0=0.5)
    with pytest.raises(ScenarioError, match=r"^\[camera\] start must be a list of 6 finite numbers"):
        CameraConfig(start=(0.0, 0.0, float("nan"), 0.0, 0.0, 0.0), goal=case.camera.goal)
    built = Scenario(name="mine", plant="free-camera", camera=case.camera, controller=ControllerConfig(gain=0.8))
    assert built.controller.law == "classic" and built.label == "scenario 'mine'"
    with pytest.raises(ScenarioError, match=r"^\[vision\] only applies to arm plants"):
        built.with_(vision={"features": "analytic"})


def test_write_run_takes_a_string_path(tmp_path):
    import vsredund
    from vsredund.record.files import write_run

    result = vsredund.run(vsredund.load("paper-case1b").with_(max_iterations=5))
    written = write_run(str(tmp_path / "out"), result.trajectory, result.metrics)
    assert [p.name for p in written] == ["trajectory.csv", "metrics.json"] and all(p.is_file() for p in written)
    assert len((tmp_path / "out" / "trajectory.csv").read_text().splitlines()) == 1 + 5
