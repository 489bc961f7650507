"""The Rerun web viewer on 127.0.0.1 only, for runs on a headless server (reached over an SSH tunnel).

One ``rerun --serve-web --bind 127.0.0.1`` process (the viewer executable shipped with rerun-sdk) hosts
both halves: the HTTP page with the wasm viewer on ``web_port`` and, on ``web_port + 1``, the gRPC proxy
the page streams the recording from. The Python SDK's ``serve_grpc`` / ``serve_web_viewer`` take no bind
address (they listen on every interface), hence the executable. Two consecutive ports, so that one
``ssh -L`` line with two forwards reaches both (the page's browser opens the gRPC stream itself).

* :func:`serve_file` — ``vsredund replay FILE.rrd --web``: the server loads the file and serves it.
* :func:`serve_live` — ``vsredund run NAME --serve``: the run streams into the server's proxy
  (``--connect``), which buffers it for viewers that open the page later; serving goes on after the run.

Both print the page's address and block until Ctrl-C (or the server exits), then stop the server.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from vsredund.errors import VsredundError

LOOPBACK = "127.0.0.1"
DEFAULT_WEB_PORT = 9090  # rerun's own default for the web viewer; gRPC on the next port
# What the .rrd files of rerun-sdk ≥ 0.23 start with (the file header's FourCC); anything else, e.g. an
# RRDtool database ("RRD\0") that shares the extension, is not a Rerun recording.
RRD_MAGIC = b"RRF2"
STARTUP_TIMEOUT_S = 30.0  # the server is listening within ~0.1 s here; generous for a loaded CI machine


def viewer_command() -> list[str]:
    """The `rerun` executable installed next to this Python (rerun-sdk's), else `python -m rerun_cli`."""
    exe_dir = Path(sys.executable).parent
    for name in ("rerun", "rerun.exe"):
        candidate = exe_dir / name
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return [str(candidate)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun_cli"]


def rerun_recording_problem(path: Path) -> str | None:
    """None if `path` starts like a Rerun recording, else what is wrong (for the error message)."""
    try:
        with path.open("rb") as f:
            head = f.read(len(RRD_MAGIC))
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if head != RRD_MAGIC:
        return f"is not a Rerun recording (it starts with {head!r}, a Rerun .rrd file with {RRD_MAGIC!r})"
    return None


@dataclass(frozen=True)
class WebAddresses:
    web_port: int  # HTTP: the page; the gRPC proxy listens on web_port + 1

    def __post_init__(self) -> None:
        if not 1 <= self.web_port <= 65534:
            raise VsredundError(f"--port must be in 1..65534 (the gRPC stream uses PORT + 1), got {self.web_port}")

    @property
    def grpc_port(self) -> int:
        return self.web_port + 1

    @property
    def proxy_url(self) -> str:
        return f"rerun+http://{LOOPBACK}:{self.grpc_port}/proxy"

    @property
    def page_url(self) -> str:
        return f"http://{LOOPBACK}:{self.web_port}/?url={quote(self.proxy_url, safe='')}"

    def banner(self) -> str:
        p, g = self.web_port, self.grpc_port
        return (
            f"Rerun web viewer (listening on {LOOPBACK} only): {self.page_url}\n"
            f"  from another machine: ssh -N -L {p}:{LOOPBACK}:{p} -L {g}:{LOOPBACK}:{g} USER@THIS_HOST,\n"
            f"  then open the address above there. Ctrl-C stops the server."
        )


def server_command(addresses: WebAddresses, rrd: Path | None = None) -> list[str]:
    """`rerun --serve-web` bound to the loopback interface, on the two ports, serving `rrd` if given."""
    command = [
        *viewer_command(),
        "--serve-web",
        "--bind",
        LOOPBACK,
        "--web-viewer-port",
        str(addresses.web_port),
        "--port",
        str(addresses.grpc_port),
    ]
    return [*command, str(rrd)] if rrd is not None else command


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        return s.connect_ex((LOOPBACK, port)) == 0


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _start(addresses: WebAddresses, rrd: Path | None) -> subprocess.Popen[bytes]:
    """The server process, once both ports accept connections; a port already taken is a clear error.

    SIGTERM (``kill``, a test's ``terminate()``) then acts like Ctrl-C, so the server is stopped with us
    rather than left listening as an orphan.
    """
    signal.signal(signal.SIGTERM, _interrupt)
    for port in (addresses.web_port, addresses.grpc_port):
        if _listening(port):
            raise VsredundError(f"port {port} on {LOOPBACK} is already in use; choose another with --port N")
    command = server_command(addresses, rrd)
    # Its log goes to a file, not a pipe: a pipe nobody drains would block the server once full.
    log = tempfile.TemporaryFile()
    try:
        # A session (process group) of its own: rerun-sdk's `rerun` is a Python launcher that starts the real
        # binary as its child, so stopping means signalling the whole group.
        server = subprocess.Popen(command, stdout=log, stderr=log, start_new_session=True)
    except OSError as exc:
        raise VsredundError(f"cannot start the Rerun viewer ({' '.join(command)}): {exc.strerror}") from None
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while not (_listening(addresses.web_port) and _listening(addresses.grpc_port)):
        if server.poll() is not None or time.monotonic() > deadline:
            _stop(server)
            log.seek(0)
            tail = log.read().decode(errors="replace").strip().splitlines()[-3:]
            raise VsredundError(f"the Rerun web viewer did not start ({' '.join(command)}): {' | '.join(tail)}")
        time.sleep(0.05)
    log.close()  # the process keeps its own descriptor
    return server


def _stop(server: subprocess.Popen[bytes]) -> None:
    """SIGTERM to the server's process group (launcher and viewer binary), SIGKILL if it lingers."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(server.pid, sig)
        except ProcessLookupError:  # the whole group is gone already
            break
        try:
            server.wait(timeout=5.0)
            break
        except subprocess.TimeoutExpired:
            continue
    server.wait()


def _serve_until_interrupted(server: subprocess.Popen[bytes]) -> None:
    try:
        server.wait()
    except KeyboardInterrupt:
        print("stopping the Rerun web viewer", file=sys.stderr)
    finally:
        _stop(server)


def serve_file(rrd: Path, addresses: WebAddresses) -> None:
    """Serve the recording `rrd` in the web viewer on 127.0.0.1 until Ctrl-C."""
    server = _start(addresses, rrd)
    print(addresses.banner(), flush=True)
    _serve_until_interrupted(server)


def serve_live(run: Callable[[str], int], addresses: WebAddresses) -> int:
    """Start the server, call ``run(proxy_url)`` (a run streaming there), keep serving until Ctrl-C.

    Returns the run's exit code; Ctrl-C during the run stops both.
    """
    server = _start(addresses, None)
    print(addresses.banner(), flush=True)
    try:
        code = run(addresses.proxy_url)
    except BaseException:
        _stop(server)
        raise
    print("run finished; the viewer keeps serving it (Ctrl-C to stop)", flush=True)
    _serve_until_interrupted(server)
    return code
