"""The README's quick start stays true: its test command is the one .ci/run runs, and its main job runs."""

from __future__ import annotations

import csv
import dataclasses
import json
import re
import shlex
import tomllib
import typing
from pathlib import Path

import numpy as np
import pytest

from vsredund.cli import main
from vsredund.config import parse_scenario
from vsredund.config.docs import SECTIONS, markdown_table, readme_table

ROOT = Path(__file__).resolve().parents[2]


def _quick_start_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"## Quick start.*?```bash\n(.*?)```", text, re.S)
    assert block, "README.md has no bash block under '## Quick start'"
    commands = [line for line in block.group(1).splitlines() if line.strip() and not line.startswith("#")]
    assert len(commands) == 2, f"the quick start must be exactly two commands, got {commands}"
    return commands


def test_ci_runs_the_readme_test_command():
    test_command = _quick_start_commands()[1]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    # the part after the venv creation is what .ci/run runs verbatim
    tail = test_command.split("&&", 1)[1].strip()
    assert tail in ci, f".ci/run does not run the README's test command: {tail!r}"


def test_readme_main_job_runs(tmp_path, monkeypatch):
    main_job = _quick_start_commands()[0]
    run = main_job.split("&&")[-1].strip()
    argv = shlex.split(run)
    assert argv[0].endswith("vsredund")
    argv = argv[1:]
    out_index = argv.index("--out") + 1
    argv[out_index] = str(tmp_path / Path(argv[out_index]).name)
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 0
    out = Path(argv[out_index])
    assert (out / "metrics.json").exists() and (out / "trajectory.csv").exists() and (out / "figure.png").exists()


def _toml_blocks() -> list[str]:
    return re.findall(r"```toml\n(.*?)```", (ROOT / "README.md").read_text(encoding="utf-8"), re.S)


def _uncommented(block: str) -> str:
    """The block with every commented-out key or table line turned back on (prose comments dropped)."""
    lines = []
    for line in block.splitlines():
        body = line[2:] if line.startswith("# ") else line
        if not line.startswith("# ") or re.match(r"\[\w+\]|\w+ *=", body):
            lines.append(body)
    return "\n".join(lines)


def test_every_readme_toml_example_is_valid_toml_commented_lines_included():
    blocks = _toml_blocks()
    assert len(blocks) >= 2, "the README's format section has a free-camera and an arm example"
    for block in blocks:
        tomllib.loads(block)
        tomllib.loads(_uncommented(block))  # a commented-out key must be valid when uncommented


def test_readme_examples_are_valid_scenarios():
    """Every scenario example; a sweep spec (``base = ...``) is checked as one by tests/sweep."""
    scenarios = [b for b in _toml_blocks() if not re.search(r"^base *=", b, re.M)]
    assert len(scenarios) >= 3
    for block in scenarios:
        parse_scenario(tomllib.loads(block), "README example")


def test_the_readme_sweep_spec_is_valid(tmp_path):
    from vsredund.sweep.spec import load_spec, plan_runs

    (spec,) = [b for b in _toml_blocks() if re.search(r"^base *=", b, re.M)]
    path = tmp_path / "spec.toml"
    path.write_text(spec, encoding="utf-8")
    assert plan_runs(load_spec(path))  # every variant validated


def test_readme_format_table_is_the_generated_one():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme_table(readme) == markdown_table(), "run: python -m vsredund.config.docs --write"


def test_the_format_table_lists_every_key_of_every_section():
    table = markdown_table()
    for section in SECTIONS:
        for f in dataclasses.fields(section):
            inner = typing.get_type_hints(section)[f.name]
            if f.metadata.get("internal") or "Config" in str(inner):
                continue  # the file path, and the nested tables (their keys are listed under their own name)
            assert f"`{f.metadata.get('key') or f.name}`" in table, f"{section.__name__}.{f.name} is not documented"


@pytest.mark.slow  # a rendered UR5 run
def test_readme_arm_example_runs_as_written(tmp_path, capsys):
    """A UR5 scenario written from the README alone, relying on the defaults (target pose, rendered features,
    tolerance): it must converge with the camera above the board."""
    (arm,) = [b for b in _toml_blocks() if 'plant = "ur5"' in b]
    path = tmp_path / "my-ur5.toml"
    path.write_text(arm, encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0, capsys.readouterr().err
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["final_error_norm"] < 2e-3
    from vsredund.robot.kinematics import ArmKinematics

    with (tmp_path / "out" / "trajectory.csv").open(encoding="utf-8") as f:
        last = list(csv.DictReader(f))[-1]
    q_final = np.array([float(last[f"q_{i}"]) for i in range(1, 7)])
    T_world_cam = ArmKinematics("ur5").camera_pose_and_jacobian(q_final)[0]
    # the goal is 0.3 m in front of a board lying on the floor: the camera ends 0.3 m above it, looking down
    # (with a board facing the floor, the same run "converged" with the camera under the floor)
    assert abs(T_world_cam[2, 3] - 0.301) < 0.01 and T_world_cam[2, 2] < -0.99
