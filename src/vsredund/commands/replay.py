"""`vsredund replay FILE.rrd`: open a recording in the Rerun viewer shipped with rerun-sdk.

Where no display exists (Linux without DISPLAY or WAYLAND_DISPLAY) it says where the file is and the exact
command to open it on another machine, and exits 1; a missing file exits 2.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, EXIT_USAGE
from vsredund.record.display import display_available

ORDER = 30


def viewer_command() -> list[str]:
    """The `rerun` executable installed next to this Python (rerun-sdk's), else `python -m rerun_cli`."""
    exe_dir = Path(sys.executable).parent
    for name in ("rerun", "rerun.exe"):
        candidate = exe_dir / name
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return [str(candidate)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun_cli"]


def _cmd_replay(args: argparse.Namespace) -> int:
    path: Path = args.file
    if not path.is_file():
        what = "is a folder, not a file" if path.is_dir() else "does not exist"
        print(f"vsredund: error: {path} {what} (record one with: vsredund run NAME --rerun {path})", file=sys.stderr)
        return EXIT_USAGE
    path = path.resolve()
    if not display_available():
        print(
            f"vsredund: no display here (neither DISPLAY nor WAYLAND_DISPLAY is set), so the viewer cannot open.\n"
            f"  recording: {path}\n"
            f"  copy it to a machine with a display and run:  rerun {path.name}\n"
            f"  (rerun comes with `pip install rerun-sdk`; use the same version, {_sdk_version()})",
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
    p.set_defaults(func=_cmd_replay)
