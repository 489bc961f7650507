"""The scenario-format key table, generated from the section declarations (one source for the loader's checks
and the documentation).

    python -m vsredund.config.docs            # print the table (Markdown)

The documentation site's *Scenario file format* page (docs/reference/scenario-format.md) holds the marker
``<!-- schema:table -->``; the MkDocs hook tools/docs_hooks.py puts this table in its place at every build,
so the published table is always the schema's.
"""

from __future__ import annotations

import argparse
import sys
import typing

from vsredund.config.fields import Section, describe
from vsredund.config.sections import (
    CameraConfig,
    ControllerConfig,
    JointLimitsConfig,
    ObstacleAvoidanceConfig,
    ObstacleConfig,
    OccluderConfig,
    OcclusionAvoidanceConfig,
    RobotConfig,
    Scenario,
    SecondaryConfig,
    TargetConfig,
    VisionConfig,
)

__all__ = ["SCHEMA_MARKER", "SECTIONS", "markdown_table"]

SCHEMA_MARKER = "<!-- schema:table -->"  # replaced by markdown_table() when the docs are built
# in the order a scenario file is usually written
SECTIONS: tuple[type[Section], ...] = (
    Scenario,
    TargetConfig,
    CameraConfig,
    ControllerConfig,
    SecondaryConfig,
    RobotConfig,
    VisionConfig,
    JointLimitsConfig,
    ObstacleConfig,
    ObstacleAvoidanceConfig,
    OccluderConfig,
    OcclusionAvoidanceConfig,
)


def _array_tables() -> frozenset[str]:
    """The tables a scenario holds as arrays of tables (``[[obstacles]]``): its ``tuple[Section, ...]`` fields."""
    tables = set()
    for tp in typing.get_type_hints(Scenario).values():
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis and isinstance(args[0], type) and issubclass(args[0], Section):
            tables.add(args[0].TABLE)
    return frozenset(tables)


def _cell(text: str) -> str:
    return text.replace("|", "\\|") if text else "–"


def markdown_table() -> str:
    """Every key of every table: type, unit, default, accepted range and meaning."""
    lines = [
        "| table | key | type | unit | default | range | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    arrays = _array_tables()
    for section in SECTIONS:
        if not section.TABLE:
            table = "(top level)"
        else:
            table = f"[[{section.TABLE}]]" if section.TABLE in arrays else f"[{section.TABLE}]"
        for row in describe(section):
            cells = (table, f"`{row.key}`", row.type, row.unit, row.default, row.valid, row.doc)
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vsredund.config.docs", description=__doc__.splitlines()[0])
    parser.parse_args(argv)
    sys.stdout.write(markdown_table())
    return 0


if __name__ == "__main__":
    sys.exit(main())
