"""Spec validation: every refusal names the spec file and the key, and comes before any run."""

from __future__ import annotations

import pytest
from sweep_helpers import FAST_SPEC, write_spec

from vsredund.cli import main
from vsredund.sweep.spec import SpecError, load_spec, plan_runs, run_id_of

GOOD = FAST_SPEC.format(runs=3)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("repeats = 3\n" + GOOD, "unknown key 'repeats'"),
        (GOOD.replace('base = "paper-case2b"', 'base = "no-such-case"'), "base = 'no-such-case'"),
        (GOOD.replace("seed = 11", "seed = -1"), "seed must be an integer >= 0"),
        (GOOD.replace("seed = 11", ""), "seed is required with [random]"),
        (GOOD.replace("runs = 3", "runs = 0"), "runs must be an integer >= 1"),
        (
            GOOD.replace("max_iterations = 250", "max_iterations = -5"),
            "[set]: max_iterations must satisfy 0 < max_iterations",
        ),
        (
            GOOD.replace('["classic", "switched"]', '["classic", "sideways"]'),
            "[grid] 'controller.projector' = 'sideways'",
        ),
        (
            GOOD.replace('"controller.projector"', '"controller.projektor"'),
            "[grid] 'controller.projektor': unknown key (did you mean 'controller.projector'? [controller] has law,",
        ),
        (  # a grid's table setting a key that [random] draws: one would silently override the other
            GOOD.replace('"controller.projector" = ["classic", "switched"]', '"controller" = [{ gain = 1.0 }]'),
            "'controller.gain' is in both [grid] and [random]",
        ),
        (
            GOOD.replace("max_iterations = 250", "controller = { gain = 0.5 }"),
            "'controller.gain' is in both [set] and [random]",
        ),
        (
            GOOD.replace('["classic", "switched"]', "[{}]").replace('"controller.projector"', '"controller"'),
            "[grid] 'controller' = {} sets no key",
        ),
        (GOOD.replace('["classic", "switched"]', "[]"), "must be a non-empty list"),
        (GOOD.replace("uniform = [0.8, 1.2]", "uniform = [1.2, 0.8]"), "needs low < high"),
        (GOOD.replace("uniform = [0.8, 1.2]", "normal = [1, 0.1]"), "[random] 'controller.gain': unknown key 'normal'"),
        (GOOD.replace("rotation_deg = 10", "rotation_deg = -1"), "rotation_deg must be a number >= 0"),
        (GOOD.replace('around = "base"', 'around = "goal"'), "around must be 'base' or a pose"),
        (GOOD + '\n"controller.e0" = { uniform = [0.0, 0.1] }\n[set.x]\n', "[set]: x: unknown key"),
        (
            GOOD.replace("[random]", '[random]\n"controller.projector" = { choice = ["norm"] }'),
            "in both [grid] and [random]",
        ),
        (
            GOOD.replace("[random]", '[random]\n"dt" = { around = "base", translation_m = 1, rotation_deg = 1 }'),
            "needs a pose",
        ),
    ],
)
def test_refused_spec_names_file_and_key(tmp_path, text, expected):
    path = write_spec(tmp_path, text)
    with pytest.raises(SpecError) as info:
        plan_runs(load_spec(path))
    assert str(info.value).startswith(f"{path}: ")
    assert expected in str(info.value)


def test_runs_without_random_refused(tmp_path):
    path = write_spec(tmp_path, 'base = "paper-case2b"\nruns = 4\n[grid]\n"controller.gain" = [0.4, 0.6]\n')
    with pytest.raises(SpecError, match="without \\[random\\] would repeat identical configs"):
        load_spec(path)


def test_variant_refused_before_any_run(tmp_path, capsys):
    # e0 = 0.4 is valid with the first grid value e1 = 0.5, refused with the second (eq 25 needs e0 < e1)
    text = GOOD.replace('"controller.projector" = ["classic", "switched"]', '"controller.e1" = [0.5, 0.3]')
    text = text.replace('"controller.gain" = { uniform = [0.8, 1.2] }', '"controller.e0" = { choice = [0.4] }')
    path = write_spec(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: the variant (controller.e1 = 0.3, " in err
    assert "[controller] e0 must be < e1" in err
    assert not out.exists()  # nothing ran, nothing was written


def test_plan_pairs_draws_across_cells_and_ids_hash_the_config(tmp_path):
    spec = load_spec(write_spec(tmp_path, GOOD))
    plan = plan_runs(spec)
    assert [(r.cell, r.draw) for r in plan] == [(c, d) for c in range(2) for d in range(3)]
    for draw in range(3):
        a, b = (r for r in plan if r.draw == draw)
        assert a.params["camera.start"] == b.params["camera.start"]  # the same draw under every cell
        assert a.params["controller.gain"] == b.params["controller.gain"]
        assert (a.params["controller.projector"], b.params["controller.projector"]) == ("classic", "switched")
        assert a.scenario.with_({"controller.projector": "switched"}) == b.scenario
    assert len({r.run_id for r in plan}) == 6
    assert all(r.run_id == run_id_of(r.scenario) and len(r.run_id) == 16 for r in plan)
    assert plan[0].scenario.max_iterations == 250  # [set] applies to every variant


def test_table_valued_grid_entry_gives_one_column_per_key(tmp_path):
    text = GOOD.replace(
        '"controller.projector" = ["classic", "switched"]',
        '"controller" = [{ projector = "classic" }, { projector = "switched", gain_schedule = "beta" }]',
    )
    plan = plan_runs(load_spec(write_spec(tmp_path, text)))
    assert plan[-1].scenario.controller.gain_schedule.value == "beta"
    assert plan[-1].params["controller.gain_schedule"] == "beta"
    assert plan[0].params["controller.projector"] == "classic"


def test_base_path_is_relative_to_the_spec(tmp_path):
    from vsredund.config import scenario_paths

    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine.toml").write_text(scenario_paths()["paper-case2b"].read_text(), encoding="utf-8")
    path = write_spec(tmp_path / "sub", 'base = "mine.toml"\n')
    assert load_spec(path).base.name == "paper-case2b"
