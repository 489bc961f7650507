"""The tutorials run as written: every python block of each page, in order, in one namespace, in an empty
temporary folder (the current directory, and on sys.path, as when a user runs them from their folder); a
block whose first line names a file (``# my_parts.py``, ``# my-case.toml``) is written to that file instead;
every ``vsredund ...`` line of a bash block is run through the command line's entry point and must exit 0.

Other shell lines are only allowed from a known list (installs, SSH): each is named in SHOWN_NOT_RUN with the
reason it is not run here. ``vsredund replay ... --web`` serves until Ctrl-C: it is started on a free port,
its page fetched over HTTP, then interrupted.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from vsredund.cli import main

DOCS = Path(__file__).resolve().parents[2] / "docs"
TUTORIALS = sorted(p.name for p in (DOCS / "tutorials").glob("*.md") if p.name != "index.md")
PAGES = ["getting-started.md", *(f"tutorials/{name}" for name in TUTORIALS)]
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)
FILE_COMMENT = re.compile(r"^# ([\w.-]+\.(?:py|toml))\s*$", re.M)
# Shell lines a page shows but this test does not run, each with the reason.
SHOWN_NOT_RUN = {
    "python3 -m venv": "the README's quick start: tests/docs/test_readme.py runs its main job, CI its test command",
    "ssh ": "a tunnel from the user's own machine to the server",
}
SERVE_TIMEOUT_S = 60.0  # the rerun server listens within ~1 s here; generous for a loaded CI machine


def _free_port_pair() -> int:
    """A port N with N and N + 1 free on 127.0.0.1 (the web viewer uses both)."""
    for _ in range(50):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        if port < 65534:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port + 1)) != 0:
                    return port
    raise RuntimeError("no two consecutive free ports")


def _serve_and_fetch(argv: list[str]) -> None:
    """Start `vsredund replay FILE --web` on a free port, fetch the page it prints, stop it with SIGINT."""
    port = _free_port_pair()
    command = [sys.executable, "-m", "vsredund", *argv, "--port", str(port)]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert server.stdout is not None
        deadline = time.monotonic() + SERVE_TIMEOUT_S
        banner = ""
        while "http://" not in banner and time.monotonic() < deadline and server.poll() is None:
            banner += server.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:\d+/\S*", banner)
        assert match, f"no address printed by {command}: {banner!r}"
        with urllib.request.urlopen(match.group(0), timeout=30) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    assert server.returncode == 0, server.stderr.read() if server.stderr else ""


def _run_shell_line(line: str) -> None:
    words = shlex.split(line, comments=True)
    while words and re.match(r"^[A-Z_]+=", words[0]):
        words.pop(0)  # PYTHONPATH=.: the folder is on sys.path already
    if not words:
        return
    if words[0] != "vsredund":
        reason = next((why for prefix, why in SHOWN_NOT_RUN.items() if line.startswith(prefix)), None)
        assert reason, f"a shell line that this test does not know how to run: {line!r}"
        return
    if "replay" in words and "--web" in words:
        _serve_and_fetch(words[1:])
        return
    assert main(words[1:]) == 0, f"exit code != 0: {line}"


def _blocks(page: str) -> list[tuple[str, str, int]]:
    """(language, code, line of the code's first line in the page) of every fenced block."""
    text = (DOCS / page).read_text(encoding="utf-8")
    return [(m.group(1), m.group(2), text.count("\n", 0, m.start(2))) for m in FENCE.finditer(text)]


def test_every_tutorial_is_in_the_index_and_tested():
    index = (DOCS / "tutorials" / "index.md").read_text(encoding="utf-8")
    assert len(TUTORIALS) >= 5
    for name in TUTORIALS:
        assert f"]({name})" in index, f"tutorials/index.md does not list {name}"


@pytest.mark.parametrize("page", PAGES)
def test_the_page_runs_as_written(page, tmp_path, monkeypatch):
    blocks = _blocks(page)
    assert any(language == "python" for language, _, _ in blocks), f"{page} has no python example"
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    modules_before = set(sys.modules)
    namespace: dict[str, object] = {"__name__": f"tutorial:{page}"}
    try:
        for language, code, line in blocks:
            named = FILE_COMMENT.match(code)
            if named:
                (tmp_path / named.group(1)).write_text(code, encoding="utf-8")
            elif language == "python":
                # padded so that a traceback points at the page's own line numbers
                exec(compile("\n" * line + code, str(DOCS / page), "exec"), namespace)
            elif language == "bash":
                for line in code.splitlines():
                    if line.strip() and not line.startswith("#"):
                        _run_shell_line(line)
            else:
                assert language in ("toml", "text"), f"{page}: a {language} block without a file name comment"
    finally:
        for name in set(sys.modules) - modules_before:  # the page's own modules (my_parts, ...)
            module = sys.modules.get(name)
            if module is not None and str(getattr(module, "__file__", "")).startswith(str(tmp_path)):
                del sys.modules[name]
