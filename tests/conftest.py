"""Shared fixtures: scenario runs are cached per session so each claim test reads the same run."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "egl")

# CI runs the property tests derandomised, so a red CI is always reproducible; locally they explore anew.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

_RUNS: dict[str, object] = {}


@pytest.fixture(scope="session")
def run_scenario():
    """run_scenario(name) -> Trajectory of the bundled scenario, computed once per test session."""
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario

    def _run(name: str):
        if name not in _RUNS:
            _RUNS[name] = build_loop(load_scenario(resolve_scenario(name))).run()
        return _RUNS[name]

    return _run
