"""Whether a viewer window can open here: asked by the Rerun sinks (``--spawn``) and by ``vsredund replay``."""

from __future__ import annotations

import os
import sys

__all__ = ["display_available"]


def display_available() -> bool:
    """False on Linux/BSD without an X11 or Wayland display; macOS and Windows always have one."""
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True
