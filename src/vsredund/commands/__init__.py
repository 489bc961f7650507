"""CLI subcommands, one module each. A module defines ``register(subparsers)`` (argparse only, no heavy
imports) and sets ``func`` on its parser; :mod:`vsredund.cli` discovers the modules here, so adding a
command never touches the others. ``ORDER`` sorts them in ``vsredund --help``."""

__all__: list[str] = []  # nothing to import from here: the CLI discovers the modules
