"""Projection operators: classical P_e (eq 2), large P_‖e‖ (eq 9), switched P_λ (eq 24).

All take the task Jacobian J (k×n) and return n×n matrices. Degenerate cases are decided by the
caller through :func:`norm_denominator`, so the same test is used by the law and the projector.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.control.linalg import pinv

# e is treated as lying in Ker(Jᵀ) when ‖Jᵀe‖ ≤ KERNEL_RTOL·‖J‖_F·‖e‖, i.e. when the cosine between e
# and the range of J is below 1e-8. The test is scale-free (unchanged if e or J is scaled), so it does
# not fire merely because ‖e‖ is small; float64 round-off on an exact kernel vector gives ≈ 1e-16.
KERNEL_RTOL = 1e-8


def classic_projector(J: NDArray[np.float64], J_pinv: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """P_e = I_n − J⁺J   (eq 2): projector onto Ker(J); rank n − rank(J), zero when J has full rank n."""
    if J_pinv is None:
        J_pinv = pinv(J)
    return np.eye(J.shape[1]) - J_pinv @ J


def norm_jacobian(e: NDArray[np.float64], J: NDArray[np.float64]) -> NDArray[np.float64]:
    """J_‖e‖ = eᵀJ / ‖e‖   (eq 5): the 1×n Jacobian of η = ‖e‖. Requires e ≠ 0."""
    return (e @ J)[np.newaxis, :] / np.linalg.norm(e)


def norm_denominator(
    e: NDArray[np.float64], J: NDArray[np.float64], e_norm: float | None = None
) -> tuple[NDArray[np.float64], float, bool]:
    """Jᵀe, the denominator eᵀJJᵀe = ‖Jᵀe‖² of eq 6, 9, 10, and whether it is degenerate.

    Degenerate means e = 0 or e ∈ Ker(Jᵀ) to within :data:`KERNEL_RTOL` (section II: the singular
    configuration of the norm task, a local minimum of the classical law). Callers fall back to the
    classical operator / law there and record the event. ``e_norm``: ‖e‖ where the caller has it already.
    """
    Jt_e = e.dot(J)  # eᵀJ = (Jᵀe)ᵀ: a vector–matrix ndarray.dot, twice as fast as J.T @ e on these sizes
    denominator = float(Jt_e.dot(Jt_e))
    if e_norm is None:
        e_norm = math.sqrt(e.dot(e))
    J_norm = math.sqrt(np.vdot(J, J))  # Frobenius norm, as np.linalg.norm(J) computes it
    degenerate = e_norm == 0.0 or denominator <= (KERNEL_RTOL * J_norm * e_norm) ** 2
    return Jt_e, denominator, degenerate


def norm_jacobian_pinv(e: NDArray[np.float64], J: NDArray[np.float64]) -> NDArray[np.float64]:
    """J_‖e‖⁺ = ‖e‖ Jᵀe / (eᵀJJᵀe)   (eq 6), n×1. Requires e ∉ Ker(Jᵀ) (see :func:`norm_denominator`)."""
    Jt_e, denominator, _ = norm_denominator(e, J)
    return (np.linalg.norm(e) / denominator * Jt_e)[:, np.newaxis]


def norm_projector_from(Jt_e: NDArray[np.float64], denominator: float) -> NDArray[np.float64]:
    """P_‖e‖ = I_n − Jᵀe eᵀJ / (eᵀJJᵀe)   (eq 9), given Jᵀe and its squared norm: rank ≥ n − 1."""
    return np.eye(Jt_e.shape[0]) - np.outer(Jt_e, Jt_e) / denominator


def norm_projector(e: NDArray[np.float64], J: NDArray[np.float64]) -> NDArray[np.float64]:
    """P_‖e‖ of eq 9; falls back to P_e (eq 2) where the norm task is singular (e = 0 or e ∈ Ker(Jᵀ))."""
    Jt_e, denominator, degenerate = norm_denominator(e, J)
    if degenerate:
        return classic_projector(J)
    return norm_projector_from(Jt_e, denominator)


def switched_projector(
    weight: float, P_norm: NDArray[np.float64], P_classic: NDArray[np.float64]
) -> NDArray[np.float64]:
    """P_λ = λ̄ P_‖e‖ + (1 − λ̄) P_e   (eq 24), λ̄ from :func:`vsredund.control.switching.switch_weight`.

    A convex combination of two projectors is not idempotent in general; at λ̄ ∈ {0, 1} it is P_e or
    P_‖e‖ exactly.
    """
    if weight == 1.0:
        return P_norm
    if weight == 0.0:
        return P_classic
    return weight * P_norm + (1.0 - weight) * P_classic


class Projection(Protocol):
    """A projector P as the controller uses it: applied to g, and formed as a matrix only when read."""

    def apply(self, g: NDArray[np.float64]) -> NDArray[np.float64]:
        """P·g."""
        ...

    def matrix(self) -> NDArray[np.float64]:
        """P (n×n)."""
        ...


class DenseProjector(NamedTuple):
    """A projector given as its matrix (your own controller's P, a test's)."""

    P: NDArray[np.float64]

    def apply(self, g: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.P @ g

    def matrix(self) -> NDArray[np.float64]:
        return self.P


class ProjectorTerms(NamedTuple):
    """One iteration's P (eq 2, 9 or 24) kept as its factors, so that P·g costs a few matrix–vector
    products and the n×n matrix is formed only when someone asks for it (a task that reads P, a test)."""

    weight: float  # λ̄: the weight of P_‖e‖ in eq 24 (0: P_e alone, 1: P_‖e‖ alone)
    Vt_range: NDArray[np.float64]  # r×n, orthonormal rows spanning J's row space: J⁺J = V_rᵀ V_r (eq 2)
    Jt_e: NDArray[np.float64]  # Jᵀe (used when weight > 0)
    denominator: float  # eᵀJJᵀe = ‖Jᵀe‖²

    @property
    def full_rank(self) -> bool:
        """rank J = n: V_r is square and orthogonal, so J⁺J = I and P_e = 0 exactly (eq 2): no motion is left
        for g (the free camera's 8×6 point task away from singularities)."""
        return self.Vt_range.shape[0] == self.Jt_e.shape[0]

    def apply(self, g: NDArray[np.float64]) -> NDArray[np.float64]:
        """P·g = λ̄ P_‖e‖ g + (1 − λ̄) P_e g   (eq 24) with P_e g = g − J⁺J g (eq 2) and
        P_‖e‖ g = g − Jᵀe (eᵀJ g) / (eᵀJJᵀe) (eq 9)."""
        w = self.weight
        Jt_e = self.Jt_e
        if w == 1.0:  # eq 24 is P_‖e‖ g alone (eq 9)
            return g - (Jt_e.dot(g) / self.denominator) * Jt_e
        if self.full_rank:  # P_e = 0 (eq 2): eq 24 is λ̄ P_‖e‖ g, with no zero vector to blend in
            return w * (g - (Jt_e.dot(g) / self.denominator) * Jt_e) if w > 0.0 else np.zeros(g.shape)
        Pe_g = g - self.Vt_range.T @ (self.Vt_range @ g)
        Pn_g = g - (Jt_e.dot(g) / self.denominator) * Jt_e if w > 0.0 else g
        return switched_projector(w, Pn_g, Pe_g)

    def matrix(self) -> NDArray[np.float64]:
        """P formed: eq 24 of P_‖e‖ (eq 9) and P_e = I − V_rᵀV_r (eq 2)."""
        n = self.Jt_e.shape[0]
        if self.weight == 1.0:
            P_classic = np.eye(n)  # not used by eq 24 at λ̄ = 1
        elif self.full_rank:
            P_classic = np.zeros((n, n))
        else:
            P_classic = np.eye(n) - self.Vt_range.T @ self.Vt_range
        P_norm = norm_projector_from(self.Jt_e, self.denominator) if self.weight > 0.0 else P_classic
        return switched_projector(self.weight, P_norm, P_classic)
