"""The import layers of DESIGN.md, enforced: every module of the package imports only modules of its own
layer or of layers below it (run-time imports; `if TYPE_CHECKING:` blocks are annotations, not dependencies).

    config, errors, resources        the bottom: frozen validated configs, the error hierarchy, package data
    control, spatial                 the paper's math (numpy only)
    plant                            the contract between the loop and its plants (plain values)
    vision                           camera conventions, features, feature tasks, corner detection
    robot, sim                       Pinocchio kinematics, the free camera, the MuJoCo arm
    servo, stops, trajectory, metrics, scenario_parts, build_arm, build, kernel, plugins, provenance
                                     the loop, assembling it from a config
    record                           files, figures, Rerun recordings (observers of the loop)
    api, check, sweep                the Python API, the regression check, parameter sweeps
    commands, cli, bench, __main__   the command line and the benchmark (the top)

Where this departs from DESIGN.md: the Python API sits above `record`, not beside `servo`, because it is a
facade over the loop *and* its recorders (``Result.write`` writes the files ``vsredund run --out`` writes).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import vsredund

PACKAGE = Path(vsredund.__file__).resolve().parent

LAYERS: tuple[tuple[str, ...], ...] = (
    ("config", "errors", "resources"),
    ("control", "spatial"),
    ("plant",),
    ("vision",),
    ("robot", "sim"),
    (
        "servo",
        "stops",
        "trajectory",
        "metrics",
        "scenario_parts",
        "build_arm",
        "build",
        "kernel",
        "plugins",
        "provenance",
    ),
    ("record",),
    ("api", "check", "sweep"),
    ("commands", "cli", "cli_util", "bench", "__main__", "__init__"),
)
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def _top(module: str) -> str:
    """The first component under vsredund (``vsredund.vision.corners.detect`` → ``vision``)."""
    return module.split(".")[1] if "." in module else "__init__"


def _modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("")
        out.append((".".join(("vsredund", *rel.parts)), path))
    return out


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def runtime_imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every vsredund import outside `if TYPE_CHECKING:` blocks, function bodies included."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: list[tuple[int, str]] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.extend((node.lineno, a.name) for a in node.names if a.name.startswith("vsredund"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("vsredund"):
            found.append((node.lineno, node.module))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def test_every_module_has_a_layer():
    unknown = sorted({_top(m) for m, _ in _modules()} - RANK.keys())
    assert not unknown, f"modules without a layer in this test (add them to LAYERS): {unknown}"


@pytest.mark.parametrize(("module", "path"), _modules(), ids=[m for m, _ in _modules()])
def test_imports_point_down(module, path):
    own = RANK[_top(module)]
    upward = [
        f"line {line}: {target} (layer {RANK[_top(target)]} > {own})"
        for line, target in runtime_imports(path)
        if _top(target) in RANK and RANK[_top(target)] > own
    ]
    assert not upward, f"{module} (layer {own}) imports upwards:\n" + "\n".join(upward)


def test_the_checker_sees_an_upward_import(tmp_path):
    """The walker must catch a violation, including one inside a function, and skip TYPE_CHECKING blocks."""
    bad = tmp_path / "bad.py"
    bad.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from vsredund.servo import ServoLoop\n"
        "def f():\n    from vsredund.commands import run\n"
    )
    assert runtime_imports(bad) == [(5, "vsredund.commands")]


def all_imports(path: Path, modules: set[str]) -> set[str]:
    """The package modules `path` imports, anywhere in the file: `if TYPE_CHECKING:` blocks and function
    bodies included (a circle hidden behind either is still two files that cannot be read apart). ``from
    vsredund.x import y`` names the module ``vsredund.x.y`` when that is one, else ``vsredund.x``."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("vsredund"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("vsredund"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in modules or f"{sub}.__init__" in modules else node.module)
    return {m if m in modules else f"{m}.__init__" for m in found}


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return circles


def test_no_import_circles_between_files():
    modules = dict(_modules())
    names = set(modules)
    graph = {m: all_imports(p, names) - {m} for m, p in modules.items()}
    assert import_circles(graph) == []


def test_the_circle_finder_sees_a_circle_behind_type_checking_and_a_function(tmp_path):
    a, b, c = tmp_path / "a.py", tmp_path / "b.py", tmp_path / "c.py"
    a.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from vsredund.b import X\n")
    b.write_text("def f():\n    from vsredund.c import Y\n")
    c.write_text("import vsredund.a\n")
    names = {"vsredund.a", "vsredund.b", "vsredund.c"}
    graph = {f"vsredund.{p.stem}": all_imports(p, names) for p in (a, b, c)}
    assert import_circles(graph) == [["vsredund.a", "vsredund.b", "vsredund.c"]]
    graph["vsredund.c"] = set()
    assert import_circles(graph) == []
