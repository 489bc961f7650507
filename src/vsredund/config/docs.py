"""The README's scenario-format table, generated from the section declarations (one source for both).

    python -m vsredund.config.docs            # print the table (Markdown)
    python -m vsredund.config.docs --check    # exit 1 when README.md's table differs from it
    python -m vsredund.config.docs --write    # rewrite README.md's table in place

The table sits between the markers ``<!-- schema:begin -->`` and ``<!-- schema:end -->`` of README.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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

__all__ = ["BEGIN", "END", "SECTIONS", "markdown_table", "readme_table", "replace_table"]

BEGIN = "<!-- schema:begin -->"
END = "<!-- schema:end -->"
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


def _cell(text: str) -> str:
    return text.replace("|", "\\|") if text else "–"


def markdown_table() -> str:
    """Every key of every table: type, unit, default, accepted range and meaning."""
    lines = [
        "| table | key | type | unit | default | range | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    for section in SECTIONS:
        table = f"[{section.TABLE}]" if section.TABLE else "(top level)"
        for row in describe(section):
            cells = (table, f"`{row.key}`", row.type, row.unit, row.default, row.valid, row.doc)
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


def readme_table(readme: str) -> str:
    """The text between the markers of `readme` (without them); ValueError when the markers are missing."""
    start, end = readme.find(BEGIN), readme.find(END)
    if start < 0 or end < start:
        raise ValueError(f"README has no {BEGIN} ... {END} block")
    return readme[start + len(BEGIN) : end].strip("\n") + "\n"


def replace_table(readme: str) -> str:
    """`readme` with the generated table between its markers."""
    readme_table(readme)  # the markers must be there
    start, end = readme.index(BEGIN) + len(BEGIN), readme.index(END)
    return readme[:start] + "\n" + markdown_table() + readme[end:]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vsredund.config.docs", description=__doc__.splitlines()[0])
    parser.add_argument("--readme", type=Path, default=Path("README.md"), help="the README to check or write")
    action = parser.add_mutually_exclusive_group()
    action.add_argument("--check", action="store_true", help="exit 1 when the README's table is not the generated one")
    action.add_argument("--write", action="store_true", help="rewrite the README's table")
    args = parser.parse_args(argv)
    if not (args.check or args.write):
        sys.stdout.write(markdown_table())
        return 0
    try:
        readme = args.readme.read_text(encoding="utf-8")
        current = readme_table(readme)
    except (OSError, ValueError) as exc:
        print(f"{args.readme}: {exc}", file=sys.stderr)
        return 2
    if args.write:
        args.readme.write_text(replace_table(readme), encoding="utf-8")
        return 0
    if current != markdown_table():
        print(f"{args.readme}: the scenario-format table differs from the schema; run {parser.prog} --write")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
