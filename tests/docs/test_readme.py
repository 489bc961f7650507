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


README_MAX_LINES = 250  # issue 18: what it is, a figure, the quick start, the CLI, links into the docs


def test_the_readme_is_short_and_its_links_lead_somewhere():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= README_MAX_LINES
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    local = [link for link in links if "://" not in link]
    assert any(link.startswith("docs/tutorials/") for link in local), "the README links into the tutorials"
    for link in local:
        assert (ROOT / link).exists(), f"README.md links to {link}, which does not exist"


def test_the_readme_command_summary_names_real_commands():
    from vsredund.cli import build_parser

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"## The command line\n\n```text\n(.*?)```", text, re.S)
    assert block, "README.md has no command summary under '## The command line'"
    subparsers = next(a for a in build_parser()._actions if a.dest == "command")
    known = set(subparsers.choices)
    named = {line.split()[1] for line in block.group(1).splitlines() if line.startswith("vsredund ")}
    assert named <= known and known <= named | {"compare", "figure"}, (named, known)


def test_getting_started_shows_the_readme_quick_start_verbatim():
    readme = re.search(r"## Quick start.*?```bash\n(.*?)```", (ROOT / "README.md").read_text(encoding="utf-8"), re.S)
    page = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    assert readme and f"```bash\n{readme.group(1)}```" in page
