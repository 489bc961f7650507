"""The compiled kernel's on-disk cache follows the sources: an edit to any file the kernel is compiled from
(its own, or a reference module whose constants and functions it imports) recompiles it; no edit reuses it.

Issue 23: numba's cache=True stamps a function with its own file only, so swapping e0 and e1 in
kernel/blocks.py left loop.py's cached machine code (which inlines blocks.py) in use.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import vsredund
from vsredund.kernel import NUMBA_AVAILABLE
from vsredund.kernel.jit import kernel_sources

pytestmark = [pytest.mark.skipif(not NUMBA_AVAILABLE, reason="the cache is numba's"), pytest.mark.slow]

# one compiled run of paper-case2b in a fresh interpreter: a number its switch weight decides, and the cache
# statistics of the outermost kernel function (hits: loaded from disk, misses: compiled)
SCRIPT = """
import json
from vsredund.config import load_scenario, scenario_paths
from vsredund.kernel import free_camera_run, loop, run_free_camera_compiled
t = run_free_camera_compiled(free_camera_run(load_scenario(scenario_paths()["paper-case2b"])))
stats = loop.free_camera_loop.stats
print(json.dumps({
    "file": loop.__file__,
    "rows": len(t),
    "weight_sum": float(t["switch_weight"].sum()),
    "hits": sum(stats.cache_hits.values()),
    "misses": sum(stats.cache_misses.values()),
}))
"""


def _run(src: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # the in-tree cache of the copy
    env["PYTHONPATH"] = str(src)
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, check=True)
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert Path(result["file"]).is_relative_to(src), "the copy is what ran"
    return result


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert text.count(old) == 1, f"{old!r} not found once in {path}"
    path.write_text(text.replace(old, new), encoding="utf-8")


def test_an_edit_to_a_callee_or_to_an_imported_constant_recompiles_and_no_edit_reuses(tmp_path):
    src = tmp_path / "src"
    package = Path(vsredund.__file__).parent
    shutil.copytree(package, src / "vsredund", ignore=shutil.ignore_patterns("__pycache__"))

    first = _run(src)
    assert first["misses"] >= 1 and first["hits"] == 0  # nothing cached yet: compiled
    again = _run(src)
    assert again["misses"] == 0 and again["hits"] >= 1  # no edit: loaded from the cache
    assert (again["rows"], again["weight_sum"]) == (first["rows"], first["weight_sum"])

    # a constant of eq 26 in the reference module the kernel imports its sigmoid from
    _edit(src / "vsredund/control/switching.py", "(e1 - e0) + 6.0))", "(e1 - e0) + 5.0))")
    edited = _run(src)
    assert edited["misses"] >= 1 and edited["hits"] == 0
    assert edited["weight_sum"] != first["weight_sum"]

    # the reproduction: e0 and e1 swapped in kernel/blocks.py, which loop.py inlines
    _edit(
        src / "vsredund/kernel/blocks.py",
        "sigmoid(error_norm, e0, e1) - SIGMOID",
        "sigmoid(error_norm, e1, e0) - SIGMOID",
    )
    swapped = _run(src)
    assert swapped["misses"] >= 1 and swapped["hits"] == 0
    assert swapped["weight_sum"] != edited["weight_sum"]


def test_the_hash_covers_the_kernel_and_the_reference_modules_it_imports_from():
    names = {p.relative_to(Path(vsredund.__file__).parent).as_posix() for p in kernel_sources()}
    # blocks.py imports the sigmoid, loop.py PINV_RCOND, KERNEL_RTOL and MIN_DEPTH_M from these
    expected = {"control/switching.py", "control/linalg.py", "control/projectors.py", "vision/features.py"}
    assert {"kernel/blocks.py", "kernel/loop.py", "kernel/jit.py", "kernel/codes.py"} | expected <= names
    assert "kernel/adapter.py" not in names  # plain Python: its edits need no recompilation
