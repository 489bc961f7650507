"""Metric values as the check shows them (vsredund.check.values), against the rules of its docstrings."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.check.values import fmt, plain


@pytest.mark.parametrize(
    ("value", "text"),
    [
        ("λ̄ ≥ 0.5", '"λ̄ ≥ 0.5"'),  # shown as written, not as \u escapes
        ("a" * 58, '"' + "a" * 58 + '"'),  # 60 characters: kept whole
        ("a" * 59, '"' + "a" * 56 + "..."),  # 61: cut to 57 and "..." (60 in all)
        ([1, 2], "[1, 2]"),
    ],
    ids=["non-ascii", "60-characters", "61-characters", "list"],
)
def test_fmt_shows_json_as_written_and_cuts_it_at_60_characters(value, text):
    # Kills: ensure_ascii dropped or True, the cut never made / at 61 / at 58 characters, another ellipsis.
    assert fmt(value) == text


def test_plain_converts_numpy_values_inside_tuples_and_lists():
    # Kills: the elements of a tuple or list not converted themselves.
    out = plain((np.float64(1.5), [np.int64(2), np.array([3.0])]))
    assert out == [1.5, [2, [3.0]]]
    assert type(out[0]) is float and type(out[1][0]) is int
