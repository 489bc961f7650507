"""The statistics of a sweep report, exact and dependency-free (math only).

- :func:`wilson_interval`: the Wilson score interval of a binomial proportion (Wilson 1927), which keeps
  its coverage near 0 and 1 where the normal ("Wald") interval collapses;
- :func:`binomial_two_sided`: the exact two-sided p-value of k successes in n trials of p = 1/2, by the
  doubled smaller tail: p = min(1, 2·Σ_{i ≤ min(k, n−k)} C(n, i) / 2ⁿ);
- :func:`mcnemar_exact`: paired binary outcomes (converged under A, under B on the same draw); only the
  discordant pairs carry information: b (A only) against c (B only), exact binomial on b of b + c;
- :func:`sign_test`: paired continuous outcomes; the sign of each non-zero difference, exact binomial.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = ["Z_95", "binomial_two_sided", "mcnemar_exact", "sign_test", "wilson_interval"]

Z_95 = 1.959963984540054  # the standard normal's 97.5 % quantile: a two-sided 95 % interval


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    if not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0  # no data: every rate is possible
    p = successes / n
    z2n = z * z / n
    center = (p + z2n / 2) / (1 + z2n)
    half = z / (1 + z2n) * math.sqrt(p * (1 - p) / n + z2n / (4 * n))
    return max(0.0, center - half), min(1.0, center + half)


def binomial_two_sided(k: int, n: int) -> float:
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got {k} of {n}")
    tail = sum(math.comb(n, i) for i in range(min(k, n - k) + 1))
    return min(1.0, 2 * tail / 2**n)


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """The exact McNemar p-value from the discordant pair counts (b: A succeeded alone, c: B alone)."""
    return binomial_two_sided(only_a, only_a + only_b)


def sign_test(differences: Iterable[float]) -> tuple[int, int, float]:
    """(positive, negative, exact two-sided p); zero differences are ties and carry no sign."""
    diffs = list(differences)
    positive = sum(d > 0 for d in diffs)
    negative = sum(d < 0 for d in diffs)
    return positive, negative, binomial_two_sided(positive, positive + negative)
