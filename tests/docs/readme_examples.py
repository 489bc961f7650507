"""The README's "Python API" code blocks, run as written: its python blocks in order in one namespace, with
the blocks that start with a file-name comment (``# my_parts.py``, ``# my-case.toml: ...``) written to files
first. A block naming a file also sees the classes defined before it (they are prepended), as the README says.

Standard library only, so that the same code runs the examples in this checkout's interpreter
(tests/docs/test_readme_python.py) and in a fresh venv holding nothing but the installed wheel
(tests/packaging/test_install.py: ``python readme_examples.py README.md`` from an empty folder).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

FENCE = re.compile(r"```(python|toml)\n(.*?)```", re.S)
FILE_COMMENT = re.compile(r"^# ([\w.-]+\.(?:py|toml))\b")
SECTION = "Python API"


def section(text: str, title: str) -> str:
    """The README's ``## title`` section, up to the next ``## `` heading."""
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else len(text)]


def python_api_blocks(readme_text: str) -> list[tuple[str, str]]:
    """(language, code) of every python and toml block of the Python API section, in order."""
    return FENCE.findall(section(readme_text, SECTION))


def run_blocks(blocks: list[tuple[str, str]], directory: Path, namespace: dict[str, object]) -> None:
    """Write the named blocks into `directory` (which must be the working directory and on sys.path, as
    for a user who runs the README's code from there) and execute the others in `namespace`."""
    defined = ""  # the code run so far, for the module file that uses the classes "above"
    for language, code in blocks:
        named = FILE_COMMENT.match(code)
        if named:
            text = (defined + "\n" + code) if language == "python" else code
            (directory / named.group(1)).write_text(text, encoding="utf-8")
            continue
        if language != "python":
            raise ValueError(f"a {language} block without a file name comment:\n{code}")
        exec(compile(code, "README.md", "exec"), namespace)
        defined += code


if __name__ == "__main__":
    here = Path.cwd()
    sys.path.insert(0, str(here))
    found = python_api_blocks(Path(sys.argv[1]).read_text(encoding="utf-8"))
    run_blocks(found, here, {"__name__": "readme"})
    print(f"ran the {len(found)} blocks of the README's {SECTION} section in {here}")
