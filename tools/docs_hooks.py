"""MkDocs hooks (mkdocs.yml `hooks:`): pages generated from the code at build time, so they cannot go stale.

* ``<!-- schema:table -->``: the scenario key table of :func:`vsredund.config.docs.markdown_table` (every key
  of every section: type, unit, default, range, meaning).
* ``<!-- cli:help -->``: the ``--help`` of every ``vsredund`` command, as argparse prints it.
* ``<!-- metrics:secondary -->``: the secondary task's measures as the docstring of :mod:`vsredund.metrics`
  defines them (their one definition), its definition list as a table.
"""

from __future__ import annotations

import argparse
import functools
import re
from typing import Any

from vsredund.config.docs import SCHEMA_MARKER, markdown_table

CLI_MARKER = "<!-- cli:help -->"
HELP_WIDTH = 100  # columns of the generated help text (argparse would read the terminal's)
SECONDARY_MARKER = "<!-- metrics:secondary -->"
# where the definitions start in vsredund.metrics's docstring (the page has its own heading)
SECONDARY_START = "**The secondary task's measures**, each defined here once."
_TERM = re.compile(r"^``(\w+)`` \((.+)\)$")  # a definition list's term: ``name`` (where it is written)
_ROLE = re.compile(r":\w+:`~?([\w.]+)`")  # a Sphinx role, :func:`a.b`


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


def _markdown(rst: str) -> str:
    """The docstring's inline markup in Markdown: ``literal`` and roles become code spans."""
    return _ROLE.sub(r"`\1`", rst).replace("``", "`")


def secondary_measures() -> str:
    """The docstring of :mod:`vsredund.metrics` from the measures' heading on, in Markdown: its paragraphs
    as they are, its definition list (a term ``name`` (where), the definition indented under it) as a table."""
    import vsredund.metrics

    doc = vsredund.metrics.__doc__ or ""
    if SECONDARY_START not in doc:
        raise ValueError(f"the docstring of vsredund.metrics no longer holds {SECONDARY_START!r}")
    blocks = []
    for block in re.split(r"\n\s*\n", doc.split(SECONDARY_START, 1)[1].strip()):
        lines = block.splitlines()
        if not _TERM.match(lines[0]):
            blocks.append(_markdown(" ".join(line.strip() for line in lines)))
            continue
        rows: list[list[str]] = []  # name, where it is written, definition
        for line in lines:
            term = _TERM.match(line)
            if term:
                rows.append([f"`{term[1]}`", term[2], ""])
            else:
                rows[-1][2] = f"{rows[-1][2]} {line.strip()}".strip()
        table = ["| name | in | definition |", "|---|---|---|"]
        table += [f"| {name} | {where} | {_markdown(definition)} |" for name, where, definition in rows]
        blocks.append("\n".join(table))
    return "\n\n".join(blocks)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    if SCHEMA_MARKER in markdown:
        markdown = markdown.replace(SCHEMA_MARKER, markdown_table())
    if CLI_MARKER in markdown:
        markdown = markdown.replace(CLI_MARKER, cli_help())
    if SECONDARY_MARKER in markdown:
        markdown = markdown.replace(SECONDARY_MARKER, secondary_measures())
    return markdown
