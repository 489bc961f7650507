"""A griffe extension for the API pages (mkdocs.yml, mkdocstrings' `extensions`): the docstrings cite other
objects with Sphinx roles (``:func:`vsredund.run```), which Markdown would print as they are; each becomes a
code span of the name (``vsredund.run``)."""

from __future__ import annotations

import re
from typing import Any

import griffe

SPHINX_ROLE = re.compile(r":(?:func|class|meth|mod|attr|data|exc|obj):`~?([^`]+)`")


class SphinxRoles(griffe.Extension):
    def on_object(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = SPHINX_ROLE.sub(r"`\1`", obj.docstring.value)
