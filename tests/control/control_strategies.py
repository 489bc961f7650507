"""Hypothesis strategies for the control tests: task Jacobians of the real shapes with a *known* SVD.

Each J is built as U diag(σ) Vᵀ from random orthogonal U (8×8) and V (n×n), so a test knows its rank, its
singular values and bases of range(J) and Ker(Jᵀ) without asking the code under test. The shapes are the
servo loop's: 8×6 (four image points, free camera or a 6-joint arm) and 8×7 (a 7-joint arm).
Rank deficiency is drawn on purpose — singular values set to exactly 0 or far below the 1e-6·σ_max cut-off
— never by accident of repeated fill values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

SHAPES = ((8, 6), (8, 7))
CUTOFF = 1e-6  # the documented pseudo-inverse cut-off (linalg.PINV_RCOND), relative to σ_max


def orthogonal(rng: np.random.Generator, n: int) -> NDArray[np.float64]:
    """A random n×n orthogonal matrix (QR of a Gaussian matrix, signs fixed by R's diagonal)."""
    q, r = np.linalg.qr(rng.normal(size=(n, n)))
    return q * np.sign(np.diag(r))


@dataclass(frozen=True)
class KnownJacobian:
    J: NDArray[np.float64]
    U: NDArray[np.float64]  # 8×8: left singular vectors, the first `len(sigma)` paired with sigma
    sigma: NDArray[np.float64]  # min(k, n) singular values, σ_max first (zeros included)
    V: NDArray[np.float64]  # n×n: right singular vectors

    @property
    def kept(self) -> NDArray[np.bool_]:
        """The singular values a pseudo-inverse with the documented cut-off keeps."""
        return self.sigma > CUTOFF * self.sigma[0]

    def pinv(self) -> NDArray[np.float64]:
        """J⁺ = V diag(1/σ_i, kept) Uᵀ, from the construction."""
        m = self.sigma.size
        inv = np.where(self.kept, 1.0 / np.where(self.kept, self.sigma, 1.0), 0.0)
        return (self.V[:, :m] * inv) @ self.U[:, :m].T

    def kernel_of_transpose(self) -> NDArray[np.float64]:
        """An orthonormal basis (columns) of Ker(Jᵀ): the left singular vectors of exactly zero σ."""
        m = self.sigma.size
        zero = np.concatenate([self.sigma == 0.0, np.ones(self.U.shape[0] - m, dtype=bool)])
        return self.U[:, zero]

    @property
    def frobenius(self) -> float:
        return float(np.sqrt(np.sum(self.sigma**2)))


def known_jacobian(seed: int, shape: tuple[int, int], sigma_max: float, ratios: list[float]) -> KnownJacobian:
    k, n = shape
    rng = np.random.default_rng(seed)
    U, V = orthogonal(rng, k), orthogonal(rng, n)
    sigma = sigma_max * np.array(sorted(ratios, reverse=True))
    m = min(k, n)
    J = (U[:, :m] * sigma) @ V[:, :m].T
    return KnownJacobian(J=J, U=U, sigma=sigma, V=V)


# Singular-value ratios σ_i/σ_max: well-conditioned ones, ones that must be kept although small (a decade
# above the cut-off) and ones that must be dropped (exactly 0, or two decades and more below the cut-off).
WELL = st.floats(0.05, 1.0)
SMALL_KEPT = st.sampled_from([1e-5, 3e-5, 1e-4])
DROPPED = st.sampled_from([0.0, 1e-8, 1e-10, 1e-13])


@st.composite
def jacobians(draw: st.DrawFn, rank_deficient: bool | None = None, small_kept: bool = True) -> KnownJacobian:
    """A J of a real shape; rank_deficient None draws either kind (a third of the draws well-conditioned)."""
    shape = draw(st.sampled_from(SHAPES))
    m = min(shape)
    if rank_deficient is None:
        rank_deficient = draw(st.integers(0, 2)) > 0
    ratio = st.one_of(WELL, SMALL_KEPT) if small_kept else WELL
    ratios = [1.0] + [draw(ratio) for _ in range(m - 1)]
    if rank_deficient:
        dropped = draw(st.integers(1, m - 1))
        for i in draw(st.permutations(range(1, m)))[:dropped]:
            ratios[i] = draw(DROPPED)
    sigma_max = draw(st.sampled_from([1e-3, 1.0, 1e3]))
    return known_jacobian(draw(st.integers(0, 2**32 - 1)), shape, sigma_max, ratios)


def error_with_cosine(kj: KnownJacobian, cosine: float, norm: float, seed: int) -> NDArray[np.float64]:
    """e with ‖e‖ = norm and ‖Jᵀe‖ = cosine·‖J‖_F·‖e‖ exactly (by construction), along the σ_max
    direction plus a part in Ker(Jᵀ) (which an 8-row J always has).

    e = norm (a u₁ + b w), u₁ the σ_max left singular vector, w a unit vector of Ker(Jᵀ): Jᵀe = norm·a·σ_max v₁,
    so cosine = a σ_max / ‖J‖_F, i.e. a = cosine ‖J‖_F / σ_max (≤ 1 for cosine ≤ 1/√rank)."""
    a = cosine * kj.frobenius / kj.sigma[0]
    assert a <= 1.0, "cosine too large for this J"
    kernel = kj.kernel_of_transpose()
    w = kernel @ np.random.default_rng(seed).normal(size=kernel.shape[1])
    w /= np.linalg.norm(w)
    return norm * (a * kj.U[:, 0] + np.sqrt(1.0 - a * a) * w)


# ‖e‖ log-uniform from 1e-8 to 1 (a normalised image error of four points is below ~1).
error_norms = st.floats(-8.0, 0.0).map(lambda x: 10.0**x)
# cosines between e and range(J) far enough from the 1e-8 kernel threshold that round-off cannot flip them:
# ≤ 1e-9 must be degenerate, ≥ 1e-7 must not (the 1e-8..1e-3 band a 1e-3 threshold would wrongly catch).
# Drawn as mantissa × decade so that every decade is sampled (hypothesis favours the ends of a float range).
degenerate_cosines = st.one_of(
    st.just(0.0), st.tuples(st.floats(1.0, 10.0), st.integers(-16, -10)).map(lambda t: t[0] * 10.0 ** t[1])
)
regular_cosines = st.tuples(st.floats(1.0, 10.0), st.integers(-7, -2)).map(lambda t: t[0] * 10.0 ** t[1])
