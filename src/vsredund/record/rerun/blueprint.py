"""The default Rerun blueprint of a servo run, laid out like the paper's Fig. 2/3."""

from __future__ import annotations

import rerun.blueprint as rrb

from vsredund.record.rerun.paths import (
    ERROR,
    ERROR_NORM,
    FEATURES,
    GAIN,
    IMAGE,
    JOINT_POSITION,
    JOINT_VELOCITY,
    SWITCH_WEIGHT,
    VELOCITY_MAIN,
    VELOCITY_SECONDARY,
    VELOCITY_TOTAL,
    WORLD,
)

__all__ = ["default_blueprint"]


def default_blueprint(*, has_joints: bool) -> rrb.Blueprint:
    """The paper's figure as views: image + 3-D | errors, ‖e‖ with λ̄, λ | velocities | joints (arms)."""
    columns: list[rrb.Container] = [
        rrb.Vertical(
            rrb.Spatial2DView(name="image: trajectories, current, desired", origin=IMAGE),
            rrb.Spatial3DView(name="3-D", origin=WORLD),
        ),
        rrb.Vertical(
            rrb.TimeSeriesView(name="features s, by the task's names", origin=FEATURES),
            rrb.TimeSeriesView(name="feature errors e_i", origin=ERROR),
            rrb.TimeSeriesView(
                name="‖e‖ and λ̄",
                origin="/",
                contents=[ERROR_NORM, SWITCH_WEIGHT],
            ),
            rrb.TimeSeriesView(name="gain λ", origin=GAIN),
        ),
        rrb.Vertical(
            rrb.TimeSeriesView(name="total camera velocity", origin=VELOCITY_TOTAL),
            rrb.TimeSeriesView(name="main task", origin=VELOCITY_MAIN),
            rrb.TimeSeriesView(name="secondary task (P g)", origin=VELOCITY_SECONDARY),
        ),
    ]
    if has_joints:
        columns.append(
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="joint positions (0 lower, 1 upper limit)",
                    origin=JOINT_POSITION,
                    axis_y=rrb.ScalarAxis(range=(-0.05, 1.05)),
                ),
                rrb.TimeSeriesView(
                    name="joint velocities (±1 at the limit)",
                    origin=JOINT_VELOCITY,
                    axis_y=rrb.ScalarAxis(range=(-1.05, 1.05)),
                ),
            )
        )
    return rrb.Blueprint(
        rrb.Horizontal(*columns, column_shares=[1.4, 1.0, 1.0, 1.0][: len(columns)]),
        rrb.TimePanel(timeline="iteration"),
        collapse_panels=False,
    )
