"""Joint positions against their limits, one panel per run (matplotlib, Agg backend), for `vsredund compare`.

Each joint is normalised to (q − q_min)/(q_max − q_min) ∈ [0, 1], so joints of different ranges share an
axis; the activation bands [0, ρ] and [1 − ρ, 1] of the run's ``[joint_limits]`` task (ρ of the run's
trajectory, else 0.1, ViSP's default) are shaded, and the limits 0 and 1 drawn as lines."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless
import matplotlib.pyplot as plt

from vsredund.trajectory import Trajectory

DEFAULT_RHO = 0.1


def plot_joint_limits(runs: Sequence[tuple[str, Trajectory]], path: Path) -> Path:
    """Write one column per (name, trajectory) of arm runs; free-camera runs get an empty, labelled panel."""
    fig, axes = plt.subplots(1, len(runs), figsize=(4.0 * len(runs), 3.2), squeeze=False, sharey=True)
    for ax, (name, traj) in zip(axes[0], runs, strict=True):
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("time [s]", fontsize=7)
        if traj.joints is None or len(traj) == 0:
            ax.text(0.5, 0.5, "no joints", ha="center", va="center", transform=ax.transAxes)
            continue
        q_min, q_max = traj.joints.q_min_rad, traj.joints.q_max_rad
        n = q_min.shape[0]
        q = traj.block("q", n)
        x = (q - q_min) / (q_max - q_min)
        t = traj.column("time")
        rho = DEFAULT_RHO if traj.band_rho is None else traj.band_rho
        ax.axhspan(0.0, rho, color="tab:red", alpha=0.12, lw=0)
        ax.axhspan(1.0 - rho, 1.0, color="tab:red", alpha=0.12, lw=0)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.axhline(1.0, color="k", lw=0.8)
        for i in range(n):
            ax.plot(t, x[:, i], lw=1.0, label=f"q{i + 1}")
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=6, ncol=2, loc="center right")
    axes[0][0].set_ylabel("(q - q_min) / (q_max - q_min)", fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
