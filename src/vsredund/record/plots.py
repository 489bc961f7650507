"""Paper-style figures (matplotlib, Agg backend): one column per run, rows as in Fig. 2 / Fig. 3 of
Marey & Chaumette 2010 — image-point trajectories, point errors, ‖e‖ (with λ̄), then the total, main
and secondary camera velocities (translations in cm/s, rotations in deg/s), and for arms the joint
positions against their limits. Runs with an occluder get its margin to the nearest feature [px] and a row
of wrist images (where it enters, where it comes closest, the last frame) when snapshots are given."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: no display is ever needed to write a figure
import matplotlib.pyplot as plt
import numpy as np

from vsredund.trajectory import OCCLUSION_MARGIN, Trajectory

_TWIST_LABELS = ("vx", "vy", "vz", "wx", "wy", "wz")
_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _plot_twist(ax: plt.Axes, t: np.ndarray, twist: np.ndarray, title: str) -> None:
    # cm/s and deg/s, the paper's units, on one axis so the figure reads like Fig. 3.
    scaled = np.column_stack([twist[:, :3] * 100.0, np.rad2deg(twist[:, 3:])])
    for i in range(6):
        ax.plot(t, scaled[:, i], color=_COLORS[i], lw=1.0, ls="-" if i < 3 else "--", label=_TWIST_LABELS[i])
    ax.set_title(title, fontsize=8)
    ax.set_ylabel("cm/s | deg/s", fontsize=7)


def plot_run(
    runs: Sequence[tuple[str, Trajectory]],
    path: Path,
    snapshots: Sequence[Sequence[tuple[str, int, np.ndarray]]] | None = None,
) -> Path:
    """Write a figure with one column per (name, trajectory); returns the path written. ``snapshots``: per
    run, the wrist images to show as (what, iteration, RGB image) (:class:`vsredund.record.snapshots`)."""
    has_arm = any(traj.joints is not None for _, traj in runs)
    has_occluder = any(OCCLUSION_MARGIN in traj.columns for _, traj in runs)
    n_rows = (7 if has_arm else 6) + (2 if has_occluder else 0)
    n_cols = len(runs)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(3.4 * n_cols, 2.0 * n_rows), squeeze=False)
    for col, (name, traj) in enumerate(runs):
        ax = axes[:, col]
        t = traj.column("iteration")
        k = traj.s_star.shape[0]
        s = traj.block("s", k)
        if traj.image_points:  # the paper's view: each point's path in the image
            for p in range(k // 2):
                ax[0].plot(s[:, 2 * p], s[:, 2 * p + 1], color=_COLORS[p % len(_COLORS)], lw=1.0)
                ax[0].plot(s[0, 2 * p], s[0, 2 * p + 1], "o", color=_COLORS[p % len(_COLORS)], ms=3)
                ax[0].plot(traj.s_star[2 * p], traj.s_star[2 * p + 1], "x", color="k", ms=5)
            ax[0].set_title(f"{name}\nimage-point trajectories (x, y)", fontsize=8)
            ax[0].invert_yaxis()  # image convention: y down
            ax[0].set_aspect("equal", adjustable="datalim")
        else:  # any other task: its features by name over time, s* dotted
            for i, label in enumerate(traj.feature_names):
                color = _COLORS[i % len(_COLORS)]
                ax[0].plot(t, s[:, i], color=color, lw=0.8, label=label)
                ax[0].axhline(traj.s_star[i], color=color, lw=0.6, ls=":")
            ax[0].legend(fontsize=5, ncol=3)
            ax[0].set_title(f"{name}\nfeatures s (s* dotted)", fontsize=8)
        ax[1].plot(t, traj.block("e", k), lw=0.8, label=list(traj.feature_names) or None)
        ax[1].set_title("feature errors e_i", fontsize=8)
        ax[2].semilogy(t, np.maximum(traj.column("error_norm"), 1e-12), color="k", lw=1.0, label="||e||")
        ax2 = ax[2].twinx()
        ax2.plot(t, traj.column("projector_weight"), color="tab:red", lw=0.8, label="P_||e|| weight")
        ax2.set_ylim(-0.05, 1.05)
        ax2.tick_params(labelsize=6)
        ax[2].set_title("||e|| (log) and weight of P_||e|| (red)", fontsize=8)
        _plot_twist(ax[3], t, traj.twist(), "total camera velocity")
        _plot_twist(ax[4], t, traj.twist("main_"), "main task")
        _plot_twist(ax[5], t, traj.twist("sec_"), "secondary task (P g)")
        if has_arm:
            if traj.joints is not None:
                q_min, q_max = traj.joints.q_min_rad, traj.joints.q_max_rad
                n = q_min.shape[0]
                q = traj.block("q", n)
                span = q_max - q_min
                ax[6].plot(t, (q - q_min) / span, lw=0.8)
                ax[6].axhline(0.0, color="k", lw=0.8)
                ax[6].axhline(1.0, color="k", lw=0.8)
                ax[6].set_title("joint positions, 0 = lower and 1 = upper limit", fontsize=8)
            else:  # a free camera in a figure with arms: no joints to show
                ax[6].axis("off")
        if has_occluder:
            _plot_occlusion(ax[-2], ax[-1], t, traj, None if snapshots is None else snapshots[col])
        ax[5 if has_arm and traj.joints is None else (-3 if has_occluder else -1)].set_xlabel("iteration", fontsize=8)
        for a in ax:
            a.tick_params(labelsize=6)
            a.grid(alpha=0.3)
    axes[3, 0].legend(fontsize=6, ncol=2, loc="upper right")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _plot_occlusion(
    ax_margin: plt.Axes,
    ax_images: plt.Axes,
    t: np.ndarray,
    traj: Trajectory,
    images: Sequence[tuple[str, int, np.ndarray]] | None,
) -> None:
    """The occluder's margin to the nearest feature [px] (gaps: not in view), and the wrist images in a strip."""
    if OCCLUSION_MARGIN in traj.columns:
        ax_margin.plot(t, traj.column(OCCLUSION_MARGIN), color="k", lw=1.0)
        ax_margin.axhline(0.0, color="tab:red", lw=0.8)
        ax_margin.set_title("occluder's image to the nearest feature [px] (red: covered)", fontsize=8)
        ax_margin.set_xlabel("iteration", fontsize=8)
    else:
        ax_margin.axis("off")
    ax_images.axis("off")
    if not images:
        return
    strip = np.concatenate([np.pad(img, ((0, 0), (0, 4), (0, 0)), constant_values=255) for _, _, img in images], 1)
    ax_images.imshow(strip)
    ax_images.set_title(" | ".join(f"{what}, it. {k}" for what, k, _ in images), fontsize=6)
