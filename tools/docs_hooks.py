"""MkDocs hooks (mkdocs.yml `hooks:`): pages generated from the code at build time, so they cannot go stale.

A page holding the marker ``<!-- schema:table -->`` gets the scenario key table of
:func:`vsredund.config.docs.markdown_table` (every key of every section: type, unit, default, range, meaning)
in its place.
"""

from __future__ import annotations

from typing import Any

from vsredund.config.docs import SCHEMA_MARKER, markdown_table


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    return markdown.replace(SCHEMA_MARKER, markdown_table()) if SCHEMA_MARKER in markdown else markdown
