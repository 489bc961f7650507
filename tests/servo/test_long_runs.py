"""Long runs and the CLI's edges: streamed rows, a clean stop on SIGINT / SIGTERM, --out checked first, a
progress line only on a terminal, provenance in metrics.json, runs named by file stem, quiet broken pipes."""

from __future__ import annotations

import hashlib
import io
import json
import os
import signal
import subprocess
import sys
import time
import tracemalloc
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import vsredund
from vsredund.api import Status, load, run
from vsredund.cli import build_parser, main
from vsredund.config import scenario_paths
from vsredund.record.files import read_trajectory_csv
from vsredund.record.progress import ProgressLine

SRC = Path(vsredund.__file__).resolve().parents[1]


def _scenario_copy(
    tmp_path: Path, base: str, stem: str, *replacements: tuple[str, str], keep_name: bool = False
) -> Path:
    """tmp_path/<stem>.toml: the bundled `base` edited, without its name key (so named by its stem) unless
    `keep_name`."""
    text = scenario_paths()[base].read_text(encoding="utf-8")
    if not keep_name:
        replacements = (*replacements, (f'name = "{base}"\n', ""))
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"{stem}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _cli(*args: str, **kwargs) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.Popen(
        [sys.executable, "-m", "vsredund.cli", *args], env=env, text=True, stderr=subprocess.PIPE, **kwargs
    )


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_a_long_run_cleanly_with_its_outputs(tmp_path, signum, code):
    # paper-case1d never converges (||e|| stalls at 5e-4): 200 000 iterations would take many seconds
    path = _scenario_copy(tmp_path, "paper-case1d", "long", ("max_iterations = 1500", "max_iterations = 200000"))
    out = tmp_path / "out"
    proc = _cli("run", str(path), "--out", str(out), stdout=subprocess.PIPE)
    partial = out / "trajectory.csv.tmp"
    deadline = time.monotonic() + 120
    # wait until the first chunk of rows is on disk (the header alone is one line)
    while not (partial.is_file() and partial.read_text(encoding="utf-8").count("\n") > 1):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run wrote no rows"
        time.sleep(0.05)
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    assert "iteration " not in stderr  # no progress line: stderr is a pipe here
    assert not partial.exists()
    columns, data = read_trajectory_csv(out / "trajectory.csv")
    metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    rows = data.shape[0]
    assert 0 < rows < 200_000
    assert metrics["iterations"] == rows and not metrics["converged"]
    assert np.array_equal(data[:, columns.index("iteration")], np.arange(rows))
    assert metrics["final_error_norm"] == data[-1, columns.index("error_norm")]
    name = signal.Signals(signum).name
    assert metrics["stop_reason"] == f"interrupted by {name} before iteration {rows}"
    event = f"interrupted: interrupted by {name} before iteration {rows} ({rows} iterations recorded)"
    assert event in metrics["events"]
    assert f"long: interrupted after {rows} iterations" in stdout


def test_a_streamed_run_writes_the_same_files_as_one_kept_in_memory(tmp_path):
    # 1500 rows: more than one chunk of the recorder
    streamed = run("paper-case1a", out=tmp_path / "streamed")
    streamed.write(tmp_path / "streamed")
    kept = run("paper-case1a")
    kept.write(tmp_path / "kept")
    for name in ("trajectory.csv", "metrics.json"):
        assert (tmp_path / "streamed" / name).read_bytes() == (tmp_path / "kept" / name).read_bytes()
    assert len(streamed.trajectory) == len(kept.trajectory) == 1500
    assert streamed.trajectory.data.shape[0] == 1  # only the last row stays in memory


def _peak_bytes(scenario, out: Path) -> int:
    tracemalloc.start()
    try:
        run(scenario, out=out)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.slow  # 20 000 iterations twice
def test_memory_of_a_streamed_run_is_flat_in_the_number_of_iterations(tmp_path):
    base = load("paper-case1d")  # never converges: runs its whole budget
    short = _peak_bytes(base.with_(max_iterations=2_000), tmp_path / "short")
    long = _peak_bytes(base.with_(max_iterations=20_000), tmp_path / "long")
    n_columns = len(read_trajectory_csv(tmp_path / "long" / "trajectory.csv")[0])
    kept_rows_bytes = 18_000 * n_columns * 8  # what keeping the 18 000 extra rows in memory would cost
    # only the secondary-share column (8 bytes a row) grows with the run
    assert len(read_trajectory_csv(tmp_path / "long" / "trajectory.csv")[1]) == 20_000
    assert long - short < 18_000 * 8 * 2 < kept_rows_bytes / 10


def test_a_bad_out_exits_2_before_any_work(tmp_path, capsys):
    a_file = tmp_path / "results.txt"
    a_file.write_text("keep me", encoding="utf-8")
    assert main(["run", "paper-case2b", "--out", str(a_file)]) == 2
    captured = capsys.readouterr()
    assert f"--out {a_file}: exists and is not a folder" in captured.err
    assert captured.out == ""  # no run summary: nothing ran
    assert a_file.read_text(encoding="utf-8") == "keep me"
    assert main(["run", "paper-case2b", "--out", str(a_file / "sub")]) == 2
    assert f"cannot create it, {a_file} is not a folder" in capsys.readouterr().err


def test_the_progress_line_shows_on_a_terminal_only():
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    assert ProgressLine.if_terminal(100, io.StringIO()) == []
    terminal = Terminal()
    line = ProgressLine(300, terminal, every=1, period_s=0.0)
    run(load("paper-case1a").with_(max_iterations=300), observers=[line])
    text = terminal.getvalue()
    assert "\riteration 300/300  ||e|| = " in text and " it/s" in text
    assert text.endswith("\r\x1b[K")  # cleared before the summary


def test_metrics_json_records_where_the_run_came_from(tmp_path, capsys):
    path = _scenario_copy(tmp_path, "paper-case2b", "my-case", ("gain = 0.5 ", "gain = 0.6 "))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    # without a name key, named by its file stem
    assert capsys.readouterr().out.startswith("my-case: converged after ")
    prov = json.loads((tmp_path / "out" / "metrics.json").read_text(encoding="utf-8"))["provenance"]
    assert prov["source"] == {
        "path": str(path.resolve()),
        "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        "modified_in_code": False,
    }
    assert prov["config"]["controller"]["gain"] == 0.6 and prov["config"]["dt"] == 0.04
    assert prov["versions"]["numpy"] == np.__version__
    assert prov["versions"]["vsredund"] == metadata.version("vsredund")
    assert set(prov["versions"]) == {"vsredund", "numpy", "mujoco", "pin", "opencv"}


def test_provenance_of_a_scenario_varied_or_built_in_code():
    varied = run(load("paper-case2b").with_(controller={"gain": 0.6}))
    assert varied.provenance["source"]["modified_in_code"] is True
    assert varied.provenance["config"]["controller"]["gain"] == 0.6
    built = run(_built_in_code())
    assert built.provenance["source"] == {"path": None, "built_in_code": True}


def _built_in_code():
    from vsredund.config import Scenario

    data = load("paper-case2b").to_mapping()
    return Scenario.from_mapping(data)


def test_an_edited_copy_is_the_run_its_name_says_in_check(tmp_path, capsys):
    # without the name key: its own run (named by its stem), a run without expectation
    path = _scenario_copy(tmp_path, "paper-case2b", "my-free", ("gain = 0.5 ", "gain = 0.6 "))
    assert main(["check", str(path), "--golden", str(tmp_path / "golden")]) == 1
    out = capsys.readouterr().out
    assert "NO EXPECTATION my-free" in out and "REGRESSION" not in out
    # keeping name = "paper-case2b": that scenario's golden file, which the higher gain no longer meets
    kept = _scenario_copy(tmp_path, "paper-case2b", "my-kept", ("gain = 0.5 ", "gain = 0.6 "), keep_name=True)
    assert main(["check", str(kept)]) == 1
    assert "REGRESSION paper-case2b: " in capsys.readouterr().out


def test_a_closed_pipe_ends_quietly():
    proc = _cli("list", stdout=subprocess.PIPE)
    proc.stdout.close()  # the reader is gone before the first line, as with `| head -1` after one line
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr


def test_an_unknown_name_gets_a_did_you_mean(capsys):
    assert main(["run", "paper-case2x"]) == 2
    err = capsys.readouterr().err
    assert "unknown scenario 'paper-case2x' (did you mean " in err and "'paper-case2b'" in err


def test_every_command_has_a_help_line_and_a_description():
    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    helps = {choice.dest: choice.help for choice in sub._choices_actions}
    assert set(helps) == set(sub.choices)
    for name, command in sub.choices.items():
        assert helps[name], name
        assert command.description, name


def test_figure_exits_1_when_a_run_does_not_converge_like_compare(tmp_path):
    assert main(["figure", "paper-case1a", "--out", str(tmp_path / "f.png")]) == 1
    assert (tmp_path / "f.png").is_file()
    assert main(["compare", "paper-case1a"]) == 1
    assert run("paper-case1a").status is Status.NOT_CONVERGED


def test_provenance_follows_an_edited_file(tmp_path):
    """The file's hash and contents are read once per version of the file (a sweep's runs share one base),
    so editing the file between two runs in one process must show in the second run's provenance.
    Kills: a cache keyed on the path alone."""
    from vsredund.provenance import provenance

    path = _scenario_copy(tmp_path, "paper-case2b", "edited", ("gain = 0.5 ", "gain = 0.6 "))
    original = path.read_bytes()
    first = provenance(load(path))
    path.write_bytes(original.replace(b"gain = 0.6 ", b"gain = 0.55"))  # same size: the mtime must tell
    os.utime(path, ns=(path.stat().st_atime_ns, path.stat().st_mtime_ns + 1_000_000))
    second = provenance(load(path))
    assert first["source"]["sha256"] == hashlib.sha256(original).hexdigest()
    assert second["source"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert second["source"]["sha256"] != first["source"]["sha256"]
    assert second["source"]["modified_in_code"] is False  # compared with the edited file, not the first one
    assert second["config"]["controller"]["gain"] == 0.55
