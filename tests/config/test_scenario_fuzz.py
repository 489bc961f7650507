"""No scenario file, however malformed or extreme, ends in a traceback.

Copies of the bundled scenarios are corrupted at random (seeded): values replaced by extreme, non-finite or
wrongly typed ones, keys deleted or duplicated, tables duplicated, the text truncated. Each copy goes through
``vsredund run FILE --out DIR`` in-process; the exit code must be 0, 1 or 2, stderr must hold no traceback, and a
refusal (exit 2) must write nothing. Iterations are capped at 30 and arm copies use analytic features, so that
the 240 cases stay fast.
"""

from __future__ import annotations

import random
import re
import tomllib
from pathlib import Path

import pytest

from vsredund.cli import main
from vsredund.config import scenarios_dir

CASES = 240
SEED = 20100503  # ICRA 2010
# Replacement values, as TOML text: extreme, non-finite, wrong types, empty.
VALUES = (
    "1e308",
    "-1e308",
    "1e-9",
    "0",
    "-1",
    "nan",
    "inf",
    "-inf",
    "1e-300",
    "true",
    '"x"',
    "[]",
    "[1, 2]",
    "[nan, 0, 1, 0, 0, 0]",
    "[0, 0, 1e-9, 0, 0, 0]",
    "[0, 0, 1e308, 0, 0, 0]",
    "[1e308, 1e308, 1e308, 1e308, 1e308, 1e308]",
    "[0, 0, 0.5, 0, 180, 0]",
    "[0, 0, -0.5, 0, 0, 0]",
    "{}",
    "1e6",
    "123456789012345678901234567890",
    "2",
    # valid but unusual: the run itself must cope
    "0.5",
    "1e3",
    "1e-6",
    "[0.05, 0, 0.4, 0, 0, 10]",
    "[0.3, -0.2, 0.6, 20, -30, 170]",
)
KEY_LINE = re.compile(r"^(\s*[A-Za-z_]+\s*=\s*)(.*?)(\s*#.*)?$")


def _prepared(path: Path) -> list[str]:
    """The file's lines with a capped budget and, for arms, analytic features (rendered runs are slow)."""
    text = path.read_text(encoding="utf-8")
    raw = tomllib.loads(text)
    lines = [line for line in text.splitlines() if not line.startswith("max_iterations")]
    head = next(i for i, line in enumerate(lines) if line.startswith("["))
    lines.insert(head, "max_iterations = 30")
    if raw["plant"] != "free-camera":
        lines = [line for line in lines if not line.startswith("features")]
        if "[vision]" not in lines:
            lines.append("[vision]")
        lines.insert(lines.index("[vision]") + 1, 'features = "analytic"')
        # the rendered-only keys would now be refused every time: keep the corruptions for the rest
        lines = [ln for ln in lines if not re.match(r"(desired|occluder_at|noise_grey_std|blur_px|antialiasing)\b", ln)]
        lines = [ln.replace('depth = "estimated"', 'depth = "current"') for ln in lines]
    return lines


def _corrupt(lines: list[str], rng: random.Random) -> str:
    lines = list(lines)
    if rng.random() < 0.25:  # a loose tolerance, so that some corrupted runs still converge in 30 iterations
        lines = [re.sub(r"^tolerance = .*", "tolerance = 0.5", line) for line in lines]
    for _ in range(rng.randint(1, 2)):
        keyed = [i for i, line in enumerate(lines) if KEY_LINE.match(line) and not line.lstrip().startswith("#")]
        tables = [i for i, line in enumerate(lines) if line.startswith("[")]
        kind = rng.choice(("value", "value", "value", "delete", "duplicate-key", "duplicate-table", "truncate"))
        if kind == "value" and keyed:
            i = rng.choice(keyed)
            m = KEY_LINE.match(lines[i])
            assert m is not None
            lines[i] = m.group(1) + rng.choice(VALUES)
        elif kind == "delete" and keyed:
            lines[rng.choice(keyed)] = ""
        elif kind == "duplicate-key" and keyed:
            i = rng.choice(keyed)
            lines.insert(i, lines[i])
        elif kind == "duplicate-table" and tables:
            lines.append(lines[rng.choice(tables)])
        elif kind == "truncate":
            text = "\n".join(lines)
            return text[: rng.randrange(len(text))]
    return "\n".join(lines) + "\n"


def test_corrupted_scenarios_never_end_in_a_traceback(tmp_path, capsys):
    rng = random.Random(SEED)
    sources = sorted(scenarios_dir().glob("*.toml"))
    prepared = {p: _prepared(p) for p in sources}
    codes: dict[int, int] = {}
    for case in range(CASES):
        source = rng.choice(sources)
        path = tmp_path / f"case{case:03d}.toml"
        path.write_text(_corrupt(prepared[source], rng), encoding="utf-8")
        out = tmp_path / f"out{case:03d}"
        code = main(["run", str(path), "--out", str(out)])
        err = capsys.readouterr().err
        context = f"case {case} (from {source.name}):\n{path.read_text(encoding='utf-8')}\nstderr: {err}"
        assert code in (0, 1, 2), context
        assert "Traceback" not in err, context
        if code == 2:
            assert not out.exists(), "a refused scenario wrote outputs: " + context
            assert err.startswith("vsredund: error: "), context
        codes[code] = codes.get(code, 0) + 1
    # the corruptions must exercise every outcome, not only the parser's refusals
    assert set(codes) == {0, 1, 2} and min(codes.values()) >= 5, codes


FREE = (scenarios_dir() / "paper-case2b.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("old", "new", "named"),
    [
        ("side = 0.2 ", "side = 1e308 ", "[target] side"),
        ("goal  = [0.0, 0.0, 0.5, 0, 0, 0]", "goal = [0.0, 0.0, 1e-9, 0, 0, 0]", "[camera] goal"),
        ("goal  = [0.0, 0.0, 0.5, 0, 0, 0]", "goal = [0.0, 0.0, 0.05, 0, 80, 0]", "[camera] goal"),  # corners behind
        ("start = [-0.1, 0.1, 1.0, 0, 0, 0]", "start = [-0.1, nan, 1.0, 0, 0, 0]", "[camera] start"),
        ("start = [-0.1, 0.1, 1.0, 0, 0, 0]", "start = [1e308, 0.1, 1.0, 0, 0, 0]", "[camera] start"),
        ("[controller]", "[target]\nside = 0.1\n[controller]", "'target'"),  # a duplicated table
    ],
)
def test_the_issues_extreme_files_are_refused_at_load_time(tmp_path, capsys, old, new, named):
    assert old in FREE
    path = tmp_path / "extreme.toml"
    path.write_text(FREE.replace(old, new, 1), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert named in err and str(path) in err and "Traceback" not in err, err
    assert not out.exists()
