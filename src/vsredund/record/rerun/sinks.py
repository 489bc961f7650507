"""Where a recording goes: its own :class:`rerun.RecordingStream` with an ``.rrd`` file, a freshly spawned
viewer and/or a running viewer at an address (any combination), and the messages when that is impossible.

Each run gets its own stream (application id ``vsredund``, recording named after the scenario), never the
global one, so that two runs in one process never mix.
"""

from __future__ import annotations

import socket
import urllib.parse
from pathlib import Path
from typing import Any

import rerun as rr
import rerun.blueprint as rrb

from vsredund.errors import VsredundError
from vsredund.record.display import display_available
from vsredund.record.rerun.paths import APPLICATION_ID

__all__ = ["DEFAULT_GRPC_PORT", "check_viewer_reachable", "grpc_url", "no_display_message", "open_stream"]

DEFAULT_GRPC_PORT = 9876


def grpc_url(addr: str) -> str:
    """A Rerun gRPC URL from ``host:port``, ``:port``, a bare port or a full ``rerun+http://…`` URL."""
    if "://" in addr:
        return addr
    host, _, port = addr.rpartition(":") if ":" in addr else ("", "", addr)
    if not port.isdigit():
        raise VsredundError(f"--connect {addr!r}: expected HOST:PORT (e.g. 127.0.0.1:{DEFAULT_GRPC_PORT}) or a URL")
    return f"rerun+http://{host or '127.0.0.1'}:{port}/proxy"


def check_viewer_reachable(addr: str, timeout_s: float = 2.0) -> None:
    """A VsredundError unless something listens at the viewer's address: Rerun's gRPC sink connects lazily
    and drops the recording silently when nobody is there, so a wrong ``--connect`` would lose the run."""
    parsed = urllib.parse.urlsplit(grpc_url(addr))
    host, port = parsed.hostname or "127.0.0.1", parsed.port or DEFAULT_GRPC_PORT
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        raise VsredundError(
            f"--connect {addr}: no Rerun viewer listening at {host}:{port} ({exc.strerror or exc}); start one there "
            f"(`rerun --port {port}`), or record to a file with `--rerun FILE.rrd` and open it with "
            "`vsredund replay FILE.rrd [--web]`"
        ) from None


def no_display_message(scenario_name: str) -> str:
    """What to do instead of ``--spawn`` where no viewer window can open."""
    return (
        "cannot spawn a Rerun viewer: no display here (neither DISPLAY nor WAYLAND_DISPLAY is set). "
        f"Record to a file instead — `vsredund run {scenario_name} --rerun {scenario_name}.rrd` — and open it "
        f"where a display exists with `rerun {scenario_name}.rrd` (or `vsredund replay {scenario_name}.rrd`), "
        "or stream to a viewer running elsewhere with `--connect HOST:PORT`"
    )


def open_stream(
    recording_name: str,
    blueprint: rrb.Blueprint,
    *,
    rrd_path: Path | None = None,
    spawn: bool = False,
    connect: str | None = None,
) -> rr.RecordingStream:
    """A new recording stream named `recording_name`, sent to the given sinks with `blueprint` as default."""
    if spawn and not display_available():
        raise VsredundError(no_display_message(recording_name))
    rec = rr.RecordingStream(APPLICATION_ID)
    sinks: list[Any] = []
    if rrd_path is not None:
        if rrd_path.parent != Path() and not rrd_path.parent.is_dir():
            raise VsredundError(f"--rerun {rrd_path}: the folder {rrd_path.parent} does not exist")
        sinks.append(rr.FileSink(str(rrd_path)))
    if spawn:
        try:
            rec.spawn(port=DEFAULT_GRPC_PORT, connect=False)  # this stream, not the (absent) global one
        except Exception as exc:  # rerun raises plain RuntimeErrors; the user needs the reason, not a traceback
            raise VsredundError(
                f"cannot spawn a Rerun viewer ({exc}); record to a file instead with "
                f"`vsredund run {recording_name} --rerun {recording_name}.rrd`, or stream with `--connect HOST:PORT`"
            ) from None
        sinks.append(rr.GrpcSink(grpc_url(str(DEFAULT_GRPC_PORT))))
    if connect is not None:
        check_viewer_reachable(connect)
        sinks.append(rr.GrpcSink(grpc_url(connect)))
    if not sinks:
        raise VsredundError("a Rerun recording needs a sink: a .rrd path, spawn=True or connect=ADDR")
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    rec.send_recording_name(recording_name)
    return rec
