"""The API pages' griffe extension (tools/griffe_sphinx_roles.py): Sphinx roles become code spans."""

from __future__ import annotations

import re
from pathlib import Path

import griffe
from tools_modules import docs_hooks, load_tool

ROOT = Path(__file__).resolve().parents[2]


def _extension():
    return load_tool("griffe_sphinx_roles").SphinxRoles()


def test_sphinx_roles_become_code_spans_and_the_rest_is_kept():
    text = "Calls :func:`vsredund.run` and :class:`~vsredund.api.Result`; ``literal`` and `code` stay."
    function = griffe.Function("f", docstring=griffe.Docstring(text))
    _extension().on_object(obj=function)
    assert function.docstring is not None
    assert function.docstring.value == "Calls `vsredund.run` and `vsredund.api.Result`; ``literal`` and `code` stay."


def test_an_object_without_a_docstring_is_left_alone():
    function = griffe.Function("f")
    _extension().on_object(obj=function)
    assert function.docstring is None


def test_the_cli_page_gets_every_commands_help_at_build_time():
    hooks = docs_hooks()
    page = (ROOT / "docs" / "reference" / "cli.md").read_text(encoding="utf-8")
    assert page.count(hooks.CLI_MARKER) == 1
    built = hooks.on_page_markdown(page, page=None, config=None, files=None)
    from vsredund.cli import build_parser

    (commands,) = [a for a in build_parser()._actions if getattr(a, "dest", None) == "command"]
    for name in commands.choices:
        assert f"### vsredund {name}\n\n```text\nusage: vsredund {name} " in built
    assert "--golden DIR" in built and "--scheduler tcp://HOST:PORT" in built  # options, as argparse prints them


def test_the_glossary_gets_the_secondary_measures_from_the_metrics_docstring():
    hooks = docs_hooks()
    page = (ROOT / "docs" / "reference" / "glossary.md").read_text(encoding="utf-8")
    assert page.count(hooks.SECONDARY_MARKER) == 1
    built = hooks.on_page_markdown(page, page=None, config=None, files=None)
    import vsredund.metrics

    # the docstring's definition list, read here on its own: a term line, then its indented definition
    terms = re.findall(r"^``(\w+)`` \((.+)\)\n((?:    .+\n)+)", vsredund.metrics.__doc__ or "", re.M)
    names = {name for name, _, _ in terms}
    assert {"pg_norm_ratio", "pg_along_g", "g_norm", "secondary_share", "realised_g_fraction"} <= names
    for name, where, definition in terms:
        text = " ".join(definition.split()).replace("``", "`")
        assert built.count(f"| `{name}` | {where} | {text} |") == 1, name
        assert built.count(text) == 1, f"{name} is defined more than once"
