"""`vsredund sweep-report`: a sweep's results per grid cell, the paired differences between cells, a figure.

Per cell: the convergence rate with its 95 % Wilson interval, the 5/50/95 % quantiles of the iterations of
the converged runs, the secondary share (``secondary_share``: mean and median), the smallest joint margin
where the plant has joints, and the outcomes (status and stop reasons). Per pair of cells, over the draws both
ran without error (the same start poses and draws, see :mod:`vsredund.sweep.sampling`): McNemar's exact
test on convergence, and sign tests on the iterations (draws both converged) and on the share of g.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vsredund.sweep.stats import mcnemar_exact, sign_test, wilson_interval
from vsredund.sweep.worker import ERROR

__all__ = ["cell_rows", "paired_rows", "plot_report", "summarise"]

Row = dict[str, Any]


def _by_cell(rows: Sequence[Row]) -> dict[int, list[Row]]:
    cells: dict[int, list[Row]] = {}
    for row in rows:
        cells.setdefault(row["cell"], []).append(row)
    return dict(sorted(cells.items()))


def _values(rows: Sequence[Row], key: str, converged_only: bool = False) -> list[float]:
    return [r[key] for r in rows if r.get(key) is not None and (r["converged"] or not converged_only)]


def _quantiles(values: Sequence[float]) -> str:
    if not values:
        return "-"
    p5, p50, p95 = np.percentile(values, [5, 50, 95])
    return f"{p5:.0f}/{p50:.0f}/{p95:.0f}"


def cell_rows(rows: Sequence[Row]) -> list[dict[str, Any]]:
    """One summary per grid cell (the numbers the table prints)."""
    out = []
    for cell, members in _by_cell(rows).items():
        ran = [r for r in members if r["status"] != ERROR]
        converged = sum(bool(r["converged"]) for r in ran)
        outcomes = Counter(r["stop_reason"] or r["status"] for r in members)
        share = _values(ran, "secondary_share")
        margins = _values(ran, "min_joint_margin")
        out.append(
            {
                "cell": cell,
                "label": members[0]["cell_label"],
                "n": len(ran),
                "errors": len(members) - len(ran),
                "converged": converged,
                "rate": converged / len(ran) if ran else float("nan"),
                "wilson": wilson_interval(converged, len(ran)),
                "iterations": _quantiles(_values(ran, "iterations", converged_only=True)),
                "share_mean": float(np.mean(share)) if share else None,
                "share_median": float(np.median(share)) if share else None,
                "min_joint_margin": (float(np.min(margins)), float(np.median(margins))) if margins else None,
                "outcomes": dict(outcomes.most_common()),
            }
        )
    return out


def paired_rows(rows: Sequence[Row]) -> list[dict[str, Any]]:
    """Every pair of cells compared draw for draw (B − A for the differences)."""
    cells = _by_cell(rows)
    out = []
    for rows_a, rows_b in itertools.combinations(cells.values(), 2):
        by_draw_b = {r["draw"]: r for r in rows_b if r["status"] != ERROR}
        pairs = [(r, by_draw_b[r["draw"]]) for r in rows_a if r["status"] != ERROR and r["draw"] in by_draw_b]
        only_a = sum(bool(ra["converged"]) and not rb["converged"] for ra, rb in pairs)
        only_b = sum(bool(rb["converged"]) and not ra["converged"] for ra, rb in pairs)
        both = [(ra, rb) for ra, rb in pairs if ra["converged"] and rb["converged"]]
        iterations = [rb["iterations"] - ra["iterations"] for ra, rb in both]
        share = [
            rb["secondary_share"] - ra["secondary_share"]
            for ra, rb in pairs
            if ra.get("secondary_share") is not None and rb.get("secondary_share") is not None
        ]
        out.append(
            {
                "a": rows_a[0]["cell_label"],
                "b": rows_b[0]["cell_label"],
                "pairs": len(pairs),
                "only_a": only_a,
                "only_b": only_b,
                "mcnemar_p": mcnemar_exact(only_a, only_b),
                "iterations": (float(np.median(iterations)), *sign_test(iterations)) if iterations else None,
                "share": (float(np.median(share)), *sign_test(share)) if share else None,
            }
        )
    return out


def _p(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}"


def summarise(rows: Sequence[Row], meta: dict[str, Any]) -> str:
    cells = cell_rows(rows)
    w = max([4, *(len(c["label"]) for c in cells)])
    lines = [
        f"sweep of {meta['base']}: {len(rows)} runs, {len(cells)} cell(s) x {meta['runs']} draw(s), "
        f"seed {meta['seed']}, engine {meta.get('engine', 'numpy')}",
        "",
        f"{'cell':<{w}} {'n':>5} {'conv.':>6} {'rate':>6}  {'95% Wilson':<15} {'iter. p5/50/95':<15} "
        f"{'share mean/med':<15} outcomes",
    ]
    for c in cells:
        low, high = c["wilson"]
        share = "-" if c["share_mean"] is None else f"{c['share_mean']:.3f}/{c['share_median']:.3f}"
        outcomes = ", ".join(f"{k}: {v}" for k, v in c["outcomes"].items())
        lines.append(
            f"{c['label']:<{w}} {c['n']:>5} {c['converged']:>6} {c['rate']:>6.3f}  [{low:.3f}, {high:.3f}]  "
            f"{c['iterations']:<15} {share:<15} {outcomes}"
        )
        if c["min_joint_margin"] is not None:
            lines.append(
                f"{'':<{w}} min joint margin: min {c['min_joint_margin'][0]:.4f} rad, "
                f"median {c['min_joint_margin'][1]:.4f} rad"
            )
        if c["errors"]:
            lines.append(f"{'':<{w}} {c['errors']} run(s) raised (status 'error', see the error column)")
    pairs = paired_rows(rows)
    if pairs:
        lines += [
            "",
            "paired over the same draws (B - A): convergence by McNemar's exact test, "
            "iterations (both converged) and share of g by the sign test",
        ]
        for p in pairs:
            lines.append(f"A = {p['a']}  vs  B = {p['b']}: {p['pairs']} pairs")
            lines.append(
                f"    convergence: A only {p['only_a']}, B only {p['only_b']}, McNemar p = {_p(p['mcnemar_p'])}"
            )
            for name, value, fmt in (("iterations", p["iterations"], ".0f"), ("share of g", p["share"], ".3f")):
                if value is not None:
                    median, plus, minus, pvalue = value
                    lines.append(
                        f"    {name}: median difference {median:{fmt}}, B higher {plus}, lower {minus}, "
                        f"sign test p = {_p(pvalue)}"
                    )
    return "\n".join(lines)


def plot_report(rows: Sequence[Row], meta: dict[str, Any], path: Path) -> Path:
    """Top: converged (filled) or not (cross) over the drawn translation offsets of the start pose, one panel
    per cell; bottom: histograms of the iterations (converged runs) and of the share of g."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = _by_cell(rows)
    pose = next((k for k in meta["random_columns"] if rows and f"{k}.dx_m" in rows[0]), None)
    top = len(cells) if pose is not None else 0
    columns = max(top, 2)
    fig = plt.figure(figsize=(3.2 * columns, 6.0 if top else 3.2), layout="constrained")
    grid = fig.add_gridspec(2 if top else 1, columns)
    for i, members in enumerate(cells.values()):
        if pose is None:
            break
        ax = fig.add_subplot(grid[0, i])
        for converged, marker, colour, label in ((True, "o", "tab:green", "converged"), (False, "x", "tab:red", "not")):
            sel = [r for r in members if bool(r["converged"]) == converged and r["status"] != ERROR]
            ax.scatter(
                [r[f"{pose}.dx_m"] * 100 for r in sel],
                [r[f"{pose}.dy_m"] * 100 for r in sel],
                s=9,
                marker=marker,
                c=colour,
                label=f"{label} ({len(sel)})",
                linewidths=0.8,
            )
        ax.set_title(members[0]["cell_label"], fontsize=8)
        ax.set_xlabel(f"{pose} offset x [cm]", fontsize=8)
        ax.set_ylabel("offset y [cm]", fontsize=8)
        ax.set_aspect("equal")
        ax.legend(fontsize=7, loc="upper right")
    row = 1 if top else 0
    half = columns // 2
    for j, (key, title) in enumerate((("iterations", "iterations (converged)"), ("secondary_share", "share of g"))):
        ax = fig.add_subplot(grid[row, j * half : (j + 1) * half] if columns > 2 else grid[row, j])
        for members in cells.values():
            values = _values([r for r in members if r["status"] != ERROR], key, converged_only=key == "iterations")
            if values:
                ax.hist(values, bins=30, histtype="step", label=members[0]["cell_label"])
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle(f"sweep of {meta['base']}: {len(rows)} runs", fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
