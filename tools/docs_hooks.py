"""MkDocs hooks (mkdocs.yml `hooks:`): pages generated from the code at build time, so they cannot go stale.

* ``<!-- schema:table -->``: the scenario key table of :func:`vsredund.config.docs.markdown_table` (every key
  of every section: type, unit, default, range, meaning).
* ``<!-- cli:help -->``: the ``--help`` of every ``vsredund`` command, as argparse prints it.
"""

from __future__ import annotations

import argparse
import functools
from typing import Any

from vsredund.config.docs import SCHEMA_MARKER, markdown_table

CLI_MARKER = "<!-- cli:help -->"
HELP_WIDTH = 100  # columns of the generated help text (argparse would read the terminal's)


def cli_help() -> str:
    """A section per subcommand holding its help text, in the order `vsredund --help` lists them."""
    from vsredund.cli import build_parser

    parser = build_parser()
    (commands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    sections = []
    for name, sub in commands.choices.items():
        sub.formatter_class = functools.partial(sub.formatter_class, width=HELP_WIDTH)
        sections.append(f"### vsredund {name}\n\n```text\n{sub.format_help().rstrip()}\n```\n")
    return "\n".join(sections)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    if SCHEMA_MARKER in markdown:
        markdown = markdown.replace(SCHEMA_MARKER, markdown_table())
    if CLI_MARKER in markdown:
        markdown = markdown.replace(CLI_MARKER, cli_help())
    return markdown
