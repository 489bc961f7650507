"""`vsredund replay FILE.rrd [--web [--port N]]`: open a recording in the Rerun viewer shipped with rerun-sdk.

Where no display exists (Linux without DISPLAY or WAYLAND_DISPLAY) it says where the file is, the exact
command to open it on another machine and the `--web` alternative, and exits 1. With `--web` it serves the
web viewer on 127.0.0.1 (see :mod:`vsredund.record.rerun_web`) until Ctrl-C. A missing file, or one that is
not a Rerun recording, exits 2.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, EXIT_USAGE
from vsredund.record.display import display_available
from vsredund.record.rerun_web import (
    DEFAULT_WEB_PORT,
    WebAddresses,
    rerun_recording_problem,
    serve_file,
    viewer_command,
)

ORDER = 30


def _cmd_replay(args: argparse.Namespace) -> int:
    path: Path = args.file
    if not path.is_file():
        what = "is a folder, not a file" if path.is_dir() else "does not exist"
        print(f"vsredund: error: {path} {what} (record one with: vsredund run NAME --rerun {path})", file=sys.stderr)
        return EXIT_USAGE
    problem = rerun_recording_problem(path)
    if problem is not None:
        print(f"vsredund: error: {path} {problem}", file=sys.stderr)
        return EXIT_USAGE
    path = path.resolve()
    if args.web:
        serve_file(path, WebAddresses(args.port))  # a bad or busy port: VsredundError, exit 2
        return EXIT_OK
    if not display_available():
        print(
            f"vsredund: no display here (neither DISPLAY nor WAYLAND_DISPLAY is set), so the viewer cannot open.\n"
            f"  recording: {path}\n"
            f"  copy it to a machine with a display and run:  rerun {path.name}\n"
            f"  (rerun comes with `pip install rerun-sdk`; use the same version, {_sdk_version()})\n"
            f"  or serve it to a browser from here: vsredund replay {path} --web",
            file=sys.stderr,
        )
        return EXIT_FAILED
    command = [*viewer_command(), str(path)]
    try:
        return subprocess.call(command)
    except OSError as exc:
        print(f"vsredund: error: cannot start the Rerun viewer ({' '.join(command)}): {exc.strerror}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        return EXIT_OK


def _sdk_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"rerun-sdk {version('rerun-sdk')}"
    except PackageNotFoundError:
        return "rerun-sdk"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="open a .rrd recording in the Rerun viewer",
        description="Open a recording written by `vsredund run NAME --rerun FILE.rrd` in the Rerun viewer.",
    )
    p.add_argument("file", type=Path, metavar="FILE.rrd", help="the recording to open")
    p.add_argument("--web", action="store_true", help="serve the web viewer on 127.0.0.1 (e.g. over an SSH tunnel)")
    p.add_argument(
        "--port",
        type=int,
        default=DEFAULT_WEB_PORT,
        metavar="N",
        help=f"--web: HTTP port of the page, gRPC on N+1 (default {DEFAULT_WEB_PORT})",
    )
    p.set_defaults(func=_cmd_replay)
