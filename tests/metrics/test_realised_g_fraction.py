"""realised_g_fraction: (P g)·g / ‖g‖² per iteration (pg_along_g); over the run Σ (P g)·g / Σ ‖g‖², in chunks."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.control import ConstantJointVelocity, ControllerConfig, RedundancyController
from vsredund.metrics import RowSummary
from vsredund.trajectory import _secondary_measures, column_names


def test_the_fraction_is_the_share_of_g_in_the_range_of_the_classic_projector():
    # J = [I_3 | 0]: P_e = I − J⁺J keeps joints 4–6 only (eq 2). g = (1, 0, 0, 1, 0, 0): P g = (0, 0, 0, 1, 0, 0),
    # (P g)·g = 1 and ‖g‖² = 2, so the realised fraction is 1/2 while ‖P g‖/‖g‖ = 1/√2.
    J = np.hstack([np.eye(3), np.zeros((3, 3))])
    g = np.array([1.0, 0, 0, 1.0, 0, 0])
    step = RedundancyController(ControllerConfig(projector="classic"), [ConstantJointVelocity(g)]).compute(
        np.array([0.1, 0.2, 0.3]), J
    )
    ratio, fraction, g_norm = _secondary_measures(step.qdot_secondary, step.g)
    assert fraction == pytest.approx(0.5, abs=1e-12)
    assert ratio == pytest.approx(2**-0.5, abs=1e-12)
    assert g_norm == pytest.approx(2**0.5, abs=1e-12)
    assert _secondary_measures(step.qdot_secondary, None) == (0.0, 0.0, 0.0)
    assert _secondary_measures(step.qdot_secondary, np.zeros(6)) == (0.0, 0.0, 0.0)  # g = 0: nothing to share


def _rows(fractions: list[float], g_norms: list[float]) -> tuple[list[str], np.ndarray]:
    columns = column_names(8, None)
    rows = np.zeros((len(fractions), len(columns)))
    rows[:, columns.index("pg_along_g")] = fractions
    rows[:, columns.index("g_norm")] = g_norms
    return columns, rows


def test_the_run_fraction_weighs_each_iteration_by_g_squared_and_does_not_depend_on_the_chunks():
    # fractions 0.5, (g = 0), 1.0, 0.25 with ‖g‖ = 2, 0, 0.1, 3: Σ f‖g‖² = 0.5·4 + 1·0.01 + 0.25·9 = 4.26 over
    # Σ ‖g‖² = 13.01 (an unweighted mean over g ≠ 0 would be 0.583…, over every row 0.4375)
    columns, rows = _rows([0.5, 0.0, 1.0, 0.25], [2.0, 0.0, 0.1, 3.0])
    whole = RowSummary(columns, None, None)
    whole.update(rows)
    chunked = RowSummary(columns, None, None)
    for chunk in (rows[:1], rows[1:3], rows[3:]):
        chunked.update(chunk)
    assert whole.realised_g_fraction() == pytest.approx(4.26 / 13.01, abs=1e-15)
    assert chunked.realised_g_fraction() == whole.realised_g_fraction()


def test_a_run_where_g_is_zero_all_along_has_fraction_zero():
    columns, rows = _rows([0.0, 0.0], [0.0, 0.0])
    summary = RowSummary(columns, None, None)
    summary.update(rows)
    assert summary.realised_g_fraction() == 0.0


def test_iterations_where_g_is_round_off_do_not_count():
    """A task whose g is scaled down to round-off (its ratio of two tiny numbers is noise) weighs nothing."""
    columns, rows = _rows([0.5, 0.97], [1.0, 1e-14])
    summary = RowSummary(columns, None, None)
    summary.update(rows)
    assert summary.realised_g_fraction() == pytest.approx(0.5, abs=1e-12)
