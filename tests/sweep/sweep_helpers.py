"""Shared by the sweep tests: writing a spec, running the CLI in a subprocess, comparing result tables."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

SRC = Path(__file__).resolve().parents[2] / "src"
# free camera, short: about 20 ms a run; the gain range makes some runs converge and others not
FAST_SPEC = """
base = "paper-case2b"
seed = 11
runs = {runs}
[set]
max_iterations = 250
[grid]
"controller.projector" = ["classic", "switched"]
[random]
"camera.start" = {{ around = "base", translation_m = 0.05, rotation_deg = 10 }}
"controller.gain" = {{ uniform = [0.8, 1.2] }}
"""


def write_spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def env() -> dict[str, str]:
    """The environment of a child process: this checkout's sources first."""
    return {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}


def sweep_process(*args: str | Path) -> subprocess.Popen[str]:
    """`vsredund sweep ...` in its own process group (so that a test can kill it and its workers at once), on the
    numpy engine: the tests compare its rows exactly with in-process runs of `vsredund.run`."""
    cmd = [sys.executable, "-m", "vsredund.cli", "sweep", *map(str, args), "--no-progress", "--engine", "numpy"]
    return subprocess.Popen(
        cmd, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


def comparable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows without what differs between two executions of the same sweep (time, which worker), in plan order."""
    drop = ("wall_time_s", "worker")
    return sorted(({k: v for k, v in r.items() if k not in drop} for r in rows), key=lambda r: (r["cell"], r["draw"]))


def flaky_runner(scenario: Any) -> Any:
    """vsredund.run, except that it raises on gains above 1.1 (a run that fails, for the error path)."""
    import vsredund

    if scenario.controller.gain > 1.1:
        raise RuntimeError(f"refusing gain {scenario.controller.gain}")
    return vsredund.run(scenario)


def wait_for(condition: Any, timeout_s: float, what: str) -> None:
    """Poll `condition()` every 50 ms; fail the test naming `what` after `timeout_s`."""
    import time

    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.05)


def kill_group(process: subprocess.Popen[Any]) -> None:
    """SIGKILL a process started with start_new_session and everything in its group, then reap it."""
    import signal

    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait(timeout=30)
