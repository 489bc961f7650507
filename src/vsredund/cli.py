"""The `vsredund` command line. Subcommands live in :mod:`vsredund.commands`, one module each.

Heavy adapters (mujoco, pinocchio, OpenCV, rerun, matplotlib) are imported inside the commands that
need them, never at module level, so `vsredund run` on a free camera stays light.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import signal
import sys
import warnings
from collections.abc import Sequence

import vsredund.commands
from vsredund.cli_util import EXIT_OK, EXIT_USAGE, exit_interrupted
from vsredund.errors import VsredundError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vsredund", description="Redundancy-based visual servoing with the large projection operator."
    )
    parser.add_argument("--version", action="version", version=f"vsredund {vsredund.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    modules = [
        importlib.import_module(f"vsredund.commands.{info.name}")
        for info in pkgutil.iter_modules(vsredund.commands.__path__)
    ]
    for module in sorted(modules, key=lambda m: (getattr(m, "ORDER", 100), m.__name__)):
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    with warnings.catch_warnings():  # restores the default display when main returns (in-process callers)
        warnings.showwarning = _warning_line
        return _main(argv)


def _warning_line(message: Warning | str, *_: object, **__: object) -> None:
    """A library warning (an old file's names read for one release) as one line on stderr, without the
    module path and source line of Python's default display."""
    print(f"vsredund: warning: {message}", file=sys.stderr)


def _main(argv: Sequence[str] | None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = int(args.func(args))
        sys.stdout.flush()  # here, not at interpreter exit, so that a closed pipe is caught below
        return code
    except VsredundError as exc:
        print(f"vsredund: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        # the reader went away (`vsredund list | head -1`): end quietly; stdout goes to /dev/null so that
        # the interpreter's final flush does not raise again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt:  # Ctrl-C outside a run's own clean stop (figure, compare, check)
        print("vsredund: interrupted", file=sys.stderr)
        return exit_interrupted(signal.SIGINT)


if __name__ == "__main__":
    sys.exit(main())
