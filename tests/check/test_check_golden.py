"""Golden files: malformed ones are refused with the file, the metric and what is expected; the review
format has one metric per line and reads back to the same object."""

from __future__ import annotations

import json

import pytest

from vsredund import check as chk
from vsredund.check import golden as golden_module
from vsredund.config import scenario_paths
from vsredund.metrics import RENAMED_METRICS


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"value": 412, "tol": 2}, "'iterations': unknown key(s) tol"),
        (412, "'iterations' must be an object"),
        ({"note": "only a note"}, "'iterations' needs one of equals, value, min, max or ignore"),
        ({"equals": 412, "abs": 2}, "equals cannot be combined"),
        ({"abs": 2, "max": 3}, "abs/rel need a value"),
        ({"value": "412"}, "value must be a number, got '412'"),
        ({"value": 412, "abs": -1}, "abs must be >= 0, got -1"),
        ({"ignore": False}, "ignore must be true"),
        # every key of each rule, one by one. Kills: a key misspelt in the rule's key list (the rule then
        # never fires for that key), and the separators of the unknown/known key lists.
        (
            {"value": 1, "tol": 2, "sigma": 3},
            "unknown key(s) tol, sigma (known: equals, value, abs, rel, min, max, ignore, note)",
        ),
        ({"equals": 1, "value": 1}, "equals cannot be combined with value/abs/rel/min/max"),
        ({"equals": 1, "rel": 0.1}, "equals cannot be combined"),
        ({"equals": 1, "min": 0}, "equals cannot be combined"),
        ({"equals": 1, "max": 2}, "equals cannot be combined"),
        ({"min": "0"}, "min must be a number, got '0'"),
        ({"max": None}, "max must be a number, got None"),
        ({"value": 1, "abs": True}, "abs must be a number, got True"),
        ({"value": 1, "rel": "1%"}, "rel must be a number, got '1%'"),
        ({"value": 1, "rel": -0.01}, "rel must be >= 0, got -0.01"),
        ({"rel": 0.1, "max": 3}, "abs/rel need a value"),
    ],
)
def test_a_malformed_spec_names_the_file_and_metric(tmp_path, spec, message):
    path = tmp_path / "paper-case2b.json"
    path.write_text(json.dumps({"metrics": {"iterations": spec}}), encoding="utf-8")
    with pytest.raises(chk.GoldenError) as exc:
        chk.load_golden(path, "paper-case2b")
    assert str(path) in str(exc.value) and message in str(exc.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "not a readable JSON file"),
        ('{"metrics": []}', 'expected an object with a "metrics" object'),
        ('{"scenario": "other", "metrics": {}}', "\"scenario\" is 'other', expected 'paper-case2b'"),
        ('{"quick": "yes", "metrics": {}}', '"quick" must be true or false'),
    ],
)
def test_a_malformed_file_is_refused(tmp_path, text, message):
    path = tmp_path / "paper-case2b.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(chk.GoldenError) as exc:
        chk.load_golden(path, "paper-case2b")
    assert str(path) in str(exc.value) and message in str(exc.value)


def test_no_file_is_no_expectation(tmp_path):
    assert chk.load_golden(tmp_path / "absent.json", "absent") is None


def test_format_golden_has_one_metric_per_line_and_reads_back(tmp_path):
    golden = {
        "scenario": "x",
        "plant": "free-camera",
        "kind": chk.DETERMINISTIC,
        "metrics": {"converged": {"equals": True}, "iterations": {"value": 412, "abs": 2, "note": "ü"}},
    }
    text = chk.format_golden(golden)
    assert '    "iterations": {"value": 412, "abs": 2, "note": "ü"}\n' in text
    assert json.loads(text) == golden
    path = tmp_path / "x.json"
    assert chk.write_golden(path, golden) is True
    assert chk.load_golden(path, "x") == golden
    assert chk.write_golden(path, golden) is False  # same text: the file is left alone


def test_every_bundled_scenario_has_a_valid_golden_file():
    missing = [t.name for t in chk.select_targets([]) if t.golden is None]
    assert not missing, f"no tests/golden/<name>.json for {missing}: run `vsredund check NAME --update` and review it"
    stray = {p.stem for p in chk.golden_dir().glob("*.json")} - set(scenario_paths())
    assert not stray, f"golden files without a bundled scenario: {sorted(stray)}"


def test_format_golden_writes_one_spec_per_line_and_keeps_non_ascii_text():
    # Written by hand from the documented layout. Kills: the "metrics" key also written as a top-level line,
    # non-ASCII notes escaped (ensure_ascii), the comma after the last metric.
    golden = {"scenario": "s", "note": "λ̄ ≥ 0.5", "metrics": {"a": {"value": 1, "abs": 2}, "b": {"equals": "≤"}}}
    assert chk.format_golden(golden) == (
        '{\n  "scenario": "s",\n  "note": "λ̄ ≥ 0.5",\n  "metrics": {\n'
        '    "a": {"value": 1, "abs": 2},\n    "b": {"equals": "≤"}\n  }\n}\n'
    )


def test_write_golden_creates_missing_folders_and_rewrites_only_a_changed_file(tmp_path):
    # Kills: mkdir without parents (a new golden folder two levels down).
    path = tmp_path / "a" / "b" / "s.json"
    golden = {"scenario": "s", "metrics": {"a": {"value": 1}}}
    assert chk.write_golden(path, golden) and not chk.write_golden(path, golden)
    assert chk.load_golden(path, "s") == golden


@pytest.mark.parametrize("checkout", [None, "without-golden"], ids=["installed", "checkout-without-golden"])
def test_without_a_checkouts_golden_folder_the_error_says_to_pass_golden(tmp_path, monkeypatch, checkout):
    # Kills: `checkout is None or not …is_dir()` → `and` (a checkout without tests/golden handed out), and the
    # advice replaced, dropped or upper-cased (`--golden DIR` is the option's spelling in `vsredund check -h`).
    monkeypatch.setattr(golden_module, "source_checkout", lambda: None if checkout is None else tmp_path)
    with pytest.raises(chk.GoldenError) as exc:
        chk.golden_dir()
    assert "not run from its checkout; pass --golden DIR (a checkout's tests/golden, or your own folder" in str(
        exc.value
    )


def test_a_checkouts_golden_folder_is_its_tests_golden(tmp_path, monkeypatch):
    (tmp_path / "tests" / "golden").mkdir(parents=True)
    monkeypatch.setattr(golden_module, "source_checkout", lambda: tmp_path)
    assert chk.golden_dir() == tmp_path / "tests" / "golden"


def test_a_golden_file_with_a_metric_name_of_vsredund_0_1_compares_it_under_todays_name(tmp_path):
    # a user's own golden file, written by `check --update` of vsredund 0.1.0
    specs = {"converged": {"equals": True}, "realised_secondary_fraction": {"value": 0.2, "rel": 0.001}}
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"scenario": "mine", "metrics": specs}), encoding="utf-8")
    with pytest.warns(FutureWarning) as caught:
        golden = chk.load_golden(path, "mine")
    assert list(golden["metrics"].items()) == [
        ("converged", {"equals": True}),
        ("realised_g_fraction", {"value": 0.2, "rel": 0.001}),
    ]
    assert [str(w.message) for w in caught] == [
        f"{path}: metric names of vsredund 0.1.0 compared under today's names (realised_secondary_fraction → "
        "realised_g_fraction); `vsredund check --update` rewrites the file: this reading goes in the next release"
    ]


def test_a_golden_file_listing_a_metric_under_its_old_and_new_name_is_refused(tmp_path):
    specs = {"realised_g_fraction": {"value": 0.2}, "realised_secondary_fraction": {"value": 0.3}}
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"scenario": "mine", "metrics": specs}), encoding="utf-8")
    with pytest.raises(chk.GoldenError) as exc:
        chk.load_golden(path, "mine")
    assert str(exc.value) == (
        f"{path}: metric 'realised_secondary_fraction' is the old name of 'realised_g_fraction', which the file "
        "lists too"
    )


def test_the_bundled_golden_files_use_todays_metric_names(recwarn):
    for target in chk.select_targets([]):
        assert target.golden is not None
        assert not set(target.golden["metrics"]) & set(RENAMED_METRICS), target.name
    assert not [w for w in recwarn if issubclass(w.category, FutureWarning)]
