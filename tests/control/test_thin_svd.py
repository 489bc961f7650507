"""thin_svd: np.linalg.svd(J, full_matrices=False) without its Python layer, bit for bit, failing the same way."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.control import linalg
from vsredund.control.linalg import thin_svd


def _matrices():
    rng = np.random.default_rng(12)
    yield rng.normal(size=(8, 6))  # the free camera's point task
    yield rng.normal(size=(8, 7))  # an arm's
    yield rng.normal(size=(6, 7))  # J_cam
    low_rank = rng.normal(size=(8, 2)) @ rng.normal(size=(2, 6))  # rank 2: σ_3.. at round-off
    yield low_rank
    yield np.zeros((8, 6))
    yield np.asfortranarray(rng.normal(size=(8, 6)))  # a column-major J
    yield rng.normal(size=(6, 8)).T  # a transposed view


@pytest.mark.parametrize("J", list(_matrices()), ids=lambda J: f"{J.shape}")
def test_same_bits_as_numpy_svd(J):
    U, sigma, Vt = thin_svd(J)
    U_np, sigma_np, Vt_np = np.linalg.svd(J, full_matrices=False)
    for ours, numpys in ((U, U_np), (sigma, sigma_np), (Vt, Vt_np)):
        assert ours.shape == numpys.shape and ours.dtype == np.float64
        np.testing.assert_array_equal(ours, numpys)
    # and a decomposition of J at all (independently of numpy's own answer)
    np.testing.assert_allclose((U * sigma) @ Vt, J, atol=1e-12)


def test_fallback_is_numpy_svd(monkeypatch):
    J = np.random.default_rng(3).normal(size=(8, 7))
    expected = thin_svd(J)
    monkeypatch.setattr(linalg, "_lapack_thin_svd", None)  # a numpy without the private gufunc
    for ours, theirs in zip(thin_svd(J), expected, strict=True):
        np.testing.assert_array_equal(ours, theirs)


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_lapack_failure_raises_like_numpy():
    J = np.ones((8, 6))
    J[3, 2] = np.nan  # LAPACK does not converge
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.svd(J, full_matrices=False)  # the behaviour thin_svd keeps
    with pytest.raises(np.linalg.LinAlgError, match=r"^SVD did not converge$"):  # numpy's own message, whole
        thin_svd(J)


@pytest.mark.filterwarnings("ignore:invalid value encountered")
@pytest.mark.parametrize("shape", [(1, 3), (3, 1), (1, 1)])
def test_lapack_failure_of_a_single_row_or_column_raises_like_numpy(shape):
    """A one-row J has a 1×n Vᵀ and a one-column J a 1×1 Vᵀ: the failure test must read the one entry every
    shape has. Kills: the NaN test on Vᵀ[1, 0] or Vᵀ[0, 1] (an IndexError instead of LinAlgError)."""
    J = np.ones(shape)
    J[0, 0] = np.nan
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.svd(J, full_matrices=False)
    with pytest.raises(np.linalg.LinAlgError, match=r"^SVD did not converge$"):
        thin_svd(J)


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_nan_decomposition_returned_like_numpy():
    J = np.ones((8, 6))
    J[3, 2] = np.inf  # LAPACK "converges" to NaN singular values: np.linalg.svd returns them, so must thin_svd
    _, sigma_np, Vt_np = np.linalg.svd(J, full_matrices=False)
    _, sigma, Vt = thin_svd(J)
    np.testing.assert_array_equal(sigma, sigma_np)
    np.testing.assert_array_equal(Vt, Vt_np)
    assert np.isnan(sigma).all()
