"""The sweep's edges as a user meets them: the command line, its exit code, its message, what it leaves behind.

A grid on a whole table next to a random key inside it (the README's pattern), an empty [grid], a misspelled
random key, `sweep-report --help`, the progress on a terminal or in a log, an interrupted sweep, a bundled
spec by name.
"""

from __future__ import annotations

import fcntl
import io
import os
import re
import shlex
import signal
import struct
import subprocess
import sys
import termios

import pytest
from sweep_helpers import FAST_SPEC, env, kill_group, wait_for, write_spec

import vsredund
from vsredund.cli import main
from vsredund.resources import bundled_sweep_paths
from vsredund.sweep import execute
from vsredund.sweep.backends import LocalBackend
from vsredund.sweep.results import PARTS_DIR, read_outcomes, read_results
from vsredund.sweep.spec import load_spec

# the README's pattern: three controllers as tables of the grid, the gain drawn inside the same [controller]
TABLE_GRID_SPEC = """
base = "paper-case2b"
seed = 2010
runs = 3
[set]
max_iterations = 40
[grid]
"controller" = [
    { projector = "classic" }, { projector = "switched" }, { projector = "switched", gain_schedule = "beta" }
]
[random]
"camera.start" = { around = "base", translation_m = 0.05, rotation_deg = 10 }
"controller.gain" = { uniform = [0.3, 0.8] }
"""
# what the grid writes for each cell, in file order (the spec above, read by eye)
TABLE_GRID_LABELS = ["projector=classic", "projector=switched", "projector=switched, gain_schedule=beta"]


def _report_rows(report: str) -> list[str]:
    """The lines of the per-cell table: between the header line and the first blank line after it."""
    lines = report.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("cell "))
    end = lines.index("", start)
    return lines[start + 1 : end]


def test_cells_of_a_table_grid_with_a_random_key_inside_are_labelled_by_the_grid(tmp_path, capsys):
    spec, out = write_spec(tmp_path, TABLE_GRID_SPEC), tmp_path / "out"
    argv = ["sweep", str(spec), "--out", str(out), "--workers", "1", "--engine", "numpy", "--no-progress"]
    assert main(argv) == 0
    capsys.readouterr()
    assert main(["sweep-report", str(out)]) == 0
    report = capsys.readouterr().out
    rows = _report_rows(report)
    assert len(rows) == 3
    for row, label in zip(rows, TABLE_GRID_LABELS, strict=True):
        assert re.match(rf"{re.escape(label)} +3 ", row), row  # the label, then n = 3 draws
    assert "gain=" not in report and "None" not in report  # no drawn value, no key the cell does not set
    assert f"A = {TABLE_GRID_LABELS[0]}  vs  B = {TABLE_GRID_LABELS[2]}: 3 pairs" in report

    rows_out, meta = read_results(out)
    assert meta["cells"] == TABLE_GRID_LABELS
    assert meta["grid_columns"] == ["controller.projector", "controller.gain_schedule"]
    assert meta["random_columns"] == ["camera.start", "controller.gain"]
    # every row has every grid column, resolved where its cell leaves it out ("constant" is the default)
    by_cell = {cell: [r for r in rows_out if r["cell"] == cell] for cell in range(3)}
    assert [{r["controller.gain_schedule"] for r in by_cell[c]} for c in range(3)] == [
        {"constant"},
        {"constant"},
        {"beta"},
    ]
    # the drawn gain is a column of its own, the same draw under every cell (paired)
    gains = [[r["controller.gain"] for r in sorted(by_cell[c], key=lambda r: r["draw"])] for c in range(3)]
    assert gains[0] == gains[1] == gains[2] and len(set(gains[0])) == 3
    assert all(0.3 <= g <= 0.8 for g in gains[0])


@pytest.mark.parametrize(
    ("table", "text"),
    [
        ("grid", 'base = "paper-case2b"\nseed = 1\n[grid]\n[random]\n"controller.gain" = { choice = [0.4] }\n'),
        ("random", 'base = "paper-case2b"\n[grid]\n"controller.gain" = [0.4, 0.6]\n[random]\n'),
    ],
)  # fmt: skip
def test_an_empty_grid_or_random_table_is_refused(tmp_path, capsys, table, text):
    spec, out = write_spec(tmp_path, text), tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]) == 2
    captured = capsys.readouterr()
    assert captured.err == (
        f"vsredund: error: {spec}: [{table}] is empty: give it at least one dotted scenario key, "
        f"or leave [{table}] out\n"
    )
    assert captured.out == "" and not out.exists()


@pytest.mark.parametrize(
    ("typo", "table", "meant", "known"),
    [
        ('"camera.strat" = { around = "base", translation_m = 0.05, rotation_deg = 10 }', "[camera]", "camera.start",
         "start, goal, fovy, width, height"),
        ('"controller.gian" = { uniform = [0.8, 1.2] }', "[controller]", "controller.gain", "law, projector, gain,"),
    ],
)  # fmt: skip
def test_a_misspelled_random_key_is_named_as_unknown(tmp_path, capsys, typo, table, meant, known):
    key = typo.split('"')[1]
    text = FAST_SPEC.format(runs=2).split("[random]")[0] + "[random]\n" + typo + "\n"
    spec, out = write_spec(tmp_path, text), tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    unknown = f"[random] '{key}': unknown key (did you mean '{meant}'? {table} has "
    assert err.startswith(f"vsredund: error: {spec}: {unknown}")
    assert known in err and "needs a pose" not in err and err.count("\n") == 1
    assert not out.exists()


def test_sweep_report_help_says_95_percent(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep-report", "--help"])
    assert exit_info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps the description
    assert "with 95% Wilson intervals" in text and "%%" not in text


def _cli(*args: str | os.PathLike[str]) -> list[str]:
    return [sys.executable, "-m", "vsredund", *map(str, args)]


def test_the_progress_bar_is_drawn_only_on_a_terminal(tmp_path):
    spec = write_spec(tmp_path, FAST_SPEC.format(runs=2))
    argv = ["sweep", spec, "--workers", "1", "--engine", "numpy"]
    piped = subprocess.run(_cli(*argv, "--out", tmp_path / "piped"), env=env(), capture_output=True, text=True)
    assert piped.returncode == 0, piped.stderr
    assert "\r" not in piped.stderr and "run/s" not in piped.stderr and "%|" not in piped.stderr
    assert piped.stderr.splitlines() == [
        f"vsredund sweep: 4 rows, 4 distinct runs, 0 already done in {tmp_path / 'piped'}, 4 to run"
    ]

    primary, secondary = os.openpty()  # stderr a terminal of 24 x 80, as in an interactive shell
    fcntl.ioctl(secondary, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    try:
        with subprocess.Popen(
            _cli(*argv, "--out", tmp_path / "tty"), env=env(), stdout=subprocess.PIPE, stderr=secondary
        ) as process:
            os.close(secondary)
            seen = b""
            while True:
                try:
                    chunk = os.read(primary, 4096)
                except OSError:  # EIO: the terminal's last writer has gone
                    break
                if not chunk:
                    break
                seen += chunk
            assert process.wait(timeout=120) == 0
    finally:
        os.close(primary)
    text = seen.decode("utf-8", "replace")
    assert "\r" in text and "4/4" in text and "run/s" in text  # tqdm's bar, rewritten in place, to its end


def test_a_log_gets_a_plain_progress_line_now_and_then(tmp_path, monkeypatch):
    monkeypatch.setattr(execute, "LOG_PERIOD_S", 0.0)  # a line at every finished batch
    text = FAST_SPEC.format(runs=3).replace("max_iterations = 250", "max_iterations = 5")
    spec = load_spec(write_spec(tmp_path, text))
    log = io.StringIO()
    execute.run_sweep(spec, tmp_path / "out", LocalBackend(1), vsredund.run, log=log)
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    progress = [line for line in lines if " runs done, " in line]
    assert progress, lines
    for line in progress:
        assert re.fullmatch(r"vsredund sweep: [1-6] of 6 runs done, 0 raised, about \d+ s left", line), line
    assert progress[-1].startswith("vsredund sweep: 6 of 6 runs done")


def _interruptible(argv: list[str]) -> subprocess.Popen[str]:
    """A sweep in its own process group, with Ctrl-C's default action even if this test runs where SIGINT is
    ignored (a background job): Python then raises KeyboardInterrupt as in a terminal."""
    return subprocess.Popen(
        argv,
        env=env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


@pytest.mark.slow
def test_an_interrupted_sweep_prints_the_command_that_resumes_it(tmp_path):
    spec, out = write_spec(tmp_path, FAST_SPEC.format(runs=150)), tmp_path / "out"
    argv = _cli("sweep", spec, "--out", out, "--workers", "1", "--engine", "numpy", "--no-progress")
    process = _interruptible(argv)
    try:
        wait_for(lambda: any((out / PARTS_DIR).glob("part-*.parquet")), 120, "the first part file")
        os.killpg(process.pid, signal.SIGINT)  # Ctrl-C: the terminal signals the whole foreground group
        _, err = process.communicate(timeout=60)
    finally:
        kill_group(process)
    assert process.returncode == 130, err
    saved = len(read_outcomes(out))
    assert 0 < saved < 300 and not (out / "results.parquet").exists()
    *_, message, command = err.splitlines()
    assert message == (
        f"vsredund sweep: interrupted; {saved} finished run(s) are saved in {out / PARTS_DIR}. The same command "
        "resumes the sweep, running only what is missing:"
    )
    words = shlex.split(command)
    assert words == ["vsredund", *map(str, argv[3:])]  # the command as given, options included
    resumed = subprocess.run(_cli(*words[1:]), env=env(), capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"300 distinct runs, {saved} already done in {out}, {300 - saved} to run" in resumed.stderr
    assert len(read_results(out)[0]) == 300


def test_sigterm_stops_a_sweep_like_ctrl_c(tmp_path):
    spec, out = write_spec(tmp_path, FAST_SPEC.format(runs=150)), tmp_path / "out"
    process = _interruptible(_cli("sweep", spec, "--out", out, "--workers", "1", "--engine", "numpy"))
    try:
        wait_for(lambda: (out / PARTS_DIR).is_dir(), 120, "the sweep to start")
        process.send_signal(signal.SIGTERM)  # to the parent only, as a batch system's kill does
        _, err = process.communicate(timeout=60)
    finally:
        kill_group(process)
    assert process.returncode == 143, err
    assert "vsredund sweep: interrupted; " in err and "The same command resumes the sweep" in err
    assert err.rstrip().endswith(f"vsredund sweep {spec} --out {out} --workers 1 --engine numpy")
    assert "Traceback" not in err


def test_a_bundled_sweep_is_found_by_name_from_anywhere(tmp_path, monkeypatch, capsys):
    assert "case2-start-ball" in bundled_sweep_paths()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "case2-start-ball").mkdir()  # a folder of that name (an earlier --out, say) does not shadow it
    argv = ["sweep", "case2-start-ball", "--runs", "2", "--out", "out", "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    assert "6 rows, 6 distinct runs" in capsys.readouterr().err  # 3 controllers x the first 2 of 1000 draws
    rows, meta = read_results(tmp_path / "out")
    assert len(rows) == 6 and meta["runs"] == 2 and meta["base"] == "paper-case2b" and meta["engine"] == "compiled"
    assert meta["spec_text"] == bundled_sweep_paths()["case2-start-ball"].read_text(encoding="utf-8")
    assert main(["list"]) == 0
    listing = capsys.readouterr().out
    assert re.search(r"^case2-start-ball +sweep +P_e vs eq 29 vs eq 31", listing, re.M)

    assert main(["sweep", "case2-start-bal", "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vsredund: error: unknown sweep 'case2-start-bal' (did you mean 'case2-start-ball'?)")
    assert main(["sweep", "sub/case2-start-ball.toml", "--out", "x"]) == 2  # a path is a file, never a name
    assert capsys.readouterr().err == "vsredund: error: sub/case2-start-ball.toml: no such sweep spec file\n"
    assert main(["sweep", "case2-start-ball", "--runs", "0", "--out", "x"]) == 2
    assert "--runs must be an integer >= 1" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case2-start-ball", "out"]  # no "x" left behind


def test_more_runs_extend_the_same_sweep(tmp_path, capsys):
    """--runs N is the spec's first N draws: a later, larger --runs reuses the runs done."""
    spec, out = write_spec(tmp_path, FAST_SPEC.format(runs=1000)), tmp_path / "out"
    base = ["sweep", str(spec), "--out", str(out), "--workers", "1", "--engine", "numpy", "--no-progress"]
    assert main([*base, "--runs", "2"]) == 0
    assert main([*base, "--runs", "3"]) == 0
    assert "6 distinct runs, 4 already done" in capsys.readouterr().err
    assert len(read_results(out)[0]) == 6
