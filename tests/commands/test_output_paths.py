"""Every output option of every command is checked before any work: an unwritable path exits 2 with one line
naming the option, the path and why, and nothing is created or run.

The unwritable paths are ones that fail for root too (tests may run as root, which ignores permission bits):
a path below a regular file, a path under /proc, and a folder made immutable with ``chattr +i`` where the
file system and the user allow it."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from vsredund.cli import main

# (command line with {out} for the output path, the option, whether it names a folder)
COMMANDS = [
    (["run", "paper-case1c", "--out", "{out}"], "--out", True),
    (["run", "paper-case1c", "--rerun", "{out}.rrd"], "--rerun", False),
    (["figure", "paper-case1c", "--out", "{out}.png"], "--out", False),
    (["compare", "paper-case1c", "--plot", "{out}.png"], "--plot", False),
    (["render", "panda-case2b", "--out", "{out}"], "--out", True),
    (["check", "paper-case1c", "--report", "{out}"], "--report", True),
    (["check", "paper-case1c", "--update", "--golden", "{out}"], "--golden", True),
    (["sweep", "{spec}", "--out", "{out}"], "--out", True),
    (["sweep-report", "{results}", "--plot", "{out}.png"], "--plot", False),
]
IDS = [f"{argv[0]} {option}" for argv, option, _ in COMMANDS]
FOLDER_OPTIONS = [pytest.param(argv, option, id=f"{argv[0]} {option}") for argv, option, folder in COMMANDS if folder]
FILE_OPTIONS = [pytest.param(argv, option, id=f"{argv[0]} {option}") for argv, option, folder in COMMANDS if not folder]


@pytest.fixture
def immutable_dir(tmp_path: Path) -> Iterator[Path]:
    """A folder nobody can create files in, root included (``chattr +i``); skipped where chattr cannot."""
    folder = tmp_path / "immutable"
    folder.mkdir()
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", str(folder)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here (needs root and a file system that supports it)")
    try:
        yield folder
    finally:
        subprocess.run([chattr, "-i", str(folder)], check=True)


def _files(root: Path) -> set[Path]:
    return set(root.rglob("*"))


def _run(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], out: str) -> tuple[int, str, str]:
    spec = tmp_path / "spec.toml"  # never read: the output is refused first
    results = tmp_path / "no-results"
    words = [w.format(out=out, spec=spec, results=results) for w in argv]
    code = main(words)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _assert_refused(code: int, out: str, err: str, option: str, shown: str, why: str) -> None:
    assert code == 2
    assert out == ""  # nothing ran: no run's summary line, no table
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"vsredund: error: {option} {shown}: "), err
    assert why in lines[0], err


def _shown(out: str, option: str, folder: bool) -> str:
    """The path the refusal names: the folder itself, or the file the command would write in it."""
    return out if folder else out + (".rrd" if option == "--rerun" else ".png")


@pytest.mark.parametrize(("argv", "option", "folder"), COMMANDS, ids=IDS)
def test_a_path_below_a_regular_file_is_refused_before_any_work(tmp_path, capsys, argv, option, folder):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder\n")
    before = _files(tmp_path)
    out = str(blocker / "out")
    code, stdout, stderr = _run(tmp_path, capsys, argv, out)
    shown = _shown(out, option, folder)
    _assert_refused(code, stdout, stderr, option, shown, f"{blocker} is not a folder")
    assert _files(tmp_path) == before


@pytest.mark.parametrize(("argv", "option", "folder"), COMMANDS, ids=IDS)
def test_a_path_under_proc_is_refused(tmp_path, capsys, argv, option, folder):
    before = _files(tmp_path)
    out = "/proc/vsredund-no-such/out"
    code, stdout, stderr = _run(tmp_path, capsys, argv, out)
    shown = _shown(out, option, folder)
    _assert_refused(code, stdout, stderr, option, shown, "cannot write in the folder /proc")
    assert _files(tmp_path) == before


@pytest.mark.parametrize(("argv", "option", "folder"), COMMANDS, ids=IDS)
def test_an_immutable_folder_is_refused(tmp_path, capsys, immutable_dir, argv, option, folder):
    before = _files(tmp_path)
    out = str(immutable_dir / "out")
    code, stdout, stderr = _run(tmp_path, capsys, argv, out)
    shown = _shown(out, option, folder)
    _assert_refused(code, stdout, stderr, option, shown, f"cannot write in the folder {immutable_dir}")
    assert _files(tmp_path) == before


@pytest.mark.parametrize(("argv", "option"), FOLDER_OPTIONS)
def test_a_folder_option_naming_a_file_is_refused(tmp_path, capsys, argv, option):
    existing = tmp_path / "a-file"
    existing.write_text("keep me\n")
    code, stdout, stderr = _run(tmp_path, capsys, argv, str(existing))
    _assert_refused(code, stdout, stderr, option, str(existing), "exists and is not a folder")
    assert existing.read_text() == "keep me\n"


@pytest.mark.parametrize(("argv", "option"), FILE_OPTIONS)
def test_a_file_option_naming_a_folder_is_refused(tmp_path, capsys, argv, option):
    suffix = ".rrd" if option == "--rerun" else ".png"
    (tmp_path / f"out{suffix}").mkdir()
    code, stdout, stderr = _run(tmp_path, capsys, argv, str(tmp_path / "out"))
    _assert_refused(code, stdout, stderr, option, str(tmp_path / f"out{suffix}"), "is a folder")


def test_the_refusal_is_one_line_from_the_installed_command(tmp_path):
    """As the user meets it: the console script, its exit code and stderr, no traceback."""
    import sys

    blocker = tmp_path / "a-file"
    blocker.write_text("")
    proc = subprocess.run(
        [sys.executable, "-m", "vsredund", "figure", "paper-case1c", "--out", str(blocker / "fig.png")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr == f"vsredund: error: --out {blocker / 'fig.png'}: cannot create it, {blocker} is not a folder\n"
    assert proc.stdout == ""
