"""The README's quick start stays true: its test command is the one .ci/run runs, and its main job runs.

The scenario-format examples and key table moved to the docs site: tests/docs/test_scenario_reference.py."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

from vsredund.cli import main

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
