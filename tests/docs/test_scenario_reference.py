"""The scenario-format reference page (docs/reference/scenario-format.md) stays true: its examples are valid
TOML (their commented-out lines too) and valid scenarios, the arm example runs as written, and its key table
is the schema's, generated at build time by the MkDocs hook (tools/docs_hooks.py). The sweep spec of the
sweeps page is a valid spec."""

from __future__ import annotations

import csv
import dataclasses
import json
import re
import tomllib
import typing
from pathlib import Path

import numpy as np
import pytest
from tools_modules import docs_hooks

from vsredund.cli import main
from vsredund.config import parse_scenario
from vsredund.config.docs import SCHEMA_MARKER, SECTIONS, markdown_table

ROOT = Path(__file__).resolve().parents[2]
FORMAT_PAGE = ROOT / "docs" / "reference" / "scenario-format.md"
SWEEPS_PAGE = ROOT / "docs" / "reference" / "sweeps.md"


def _toml_blocks(page: Path) -> list[str]:
    return re.findall(r"```toml\n(.*?)```", page.read_text(encoding="utf-8"), re.S)


def _uncommented(block: str) -> str:
    """The block with every commented-out key or table line turned back on (prose comments dropped)."""
    lines = []
    for line in block.splitlines():
        body = line[2:] if line.startswith("# ") else line
        if not line.startswith("# ") or re.match(r"\[\w+\]|\w+ *=", body):
            lines.append(body)
    return "\n".join(lines)


def test_every_format_example_is_valid_toml_commented_lines_included():
    blocks = _toml_blocks(FORMAT_PAGE)
    assert len(blocks) >= 2, "the format page has a free-camera and an arm example"
    for block in blocks:
        tomllib.loads(block)
        tomllib.loads(_uncommented(block))  # a commented-out key must be valid when uncommented


def test_format_examples_are_valid_scenarios():
    blocks = _toml_blocks(FORMAT_PAGE)
    assert any('plant = "free-camera"' in b for b in blocks) and any('plant = "ur5"' in b for b in blocks)
    for block in blocks:
        parse_scenario(tomllib.loads(block), "scenario-format example")


def test_the_sweeps_page_spec_is_valid(tmp_path):
    from vsredund.sweep.spec import load_spec, plan_runs

    (spec,) = [b for b in _toml_blocks(SWEEPS_PAGE) if re.search(r"^base *=", b, re.M)]
    path = tmp_path / "spec.toml"
    path.write_text(spec, encoding="utf-8")
    assert plan_runs(load_spec(path))  # every variant validated


def test_the_key_table_is_generated_into_the_page_at_build_time():
    page = FORMAT_PAGE.read_text(encoding="utf-8")
    assert page.count(SCHEMA_MARKER) == 1, "the page must hold the marker the hook replaces"
    built = docs_hooks().on_page_markdown(page, page=None, config=None, files=None)
    assert SCHEMA_MARKER not in built and markdown_table() in built
    other = "# A page\n\nno marker here\n"
    assert docs_hooks().on_page_markdown(other, page=None, config=None, files=None) == other


def test_the_key_table_lists_every_key_of_every_section():
    table = markdown_table()
    for section in SECTIONS:
        for f in dataclasses.fields(section):
            inner = typing.get_type_hints(section)[f.name]
            if f.metadata.get("internal") or "Config" in str(inner):
                continue  # the file path, and the nested tables (their keys are listed under their own name)
            assert f"`{f.metadata.get('key') or f.name}`" in table, f"{section.__name__}.{f.name} is not documented"


def test_the_key_table_names_tables_as_a_file_writes_them():
    rows = [line.split(" | ")[0].lstrip("| ") for line in markdown_table().splitlines()[2:]]
    assert set(rows) >= {"(top level)", "[controller]", "[[obstacles]]", "[obstacle_avoidance]"}
    assert "[obstacles]" not in rows  # an array of tables: one [[obstacles]] entry per obstacle


@pytest.mark.slow  # a rendered UR5 run
def test_the_arm_example_runs_as_written(tmp_path, capsys):
    """A UR5 scenario written from the page alone, relying on the defaults (target pose, rendered features,
    tolerance): it must converge with the camera above the board."""
    (arm,) = [b for b in _toml_blocks(FORMAT_PAGE) if 'plant = "ur5"' in b]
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
