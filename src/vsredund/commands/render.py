"""`vsredund render SCENARIO --out DIR [--pretty]`: the wrist image and an outside view at the start."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vsredund.cli_util import EXIT_OK, EXIT_USAGE, check_output

__all__ = ["ORDER", "register"]

ORDER = 10


def _cmd_render(args: argparse.Namespace) -> int:
    from vsredund.build_arm import arm_start
    from vsredund.config import load_scenario, resolve_scenario

    check_output("--out", args.out, folder=True)
    scenario = load_scenario(resolve_scenario(args.scenario))
    if not scenario.plant.is_arm:
        name = scenario.name
        print(f"vsredund: error: {name} is a free-camera scenario: there is no scene to render", file=sys.stderr)
        return EXIT_USAGE
    from vsredund.sim.mujoco import render_views

    _, q_start, T_world_target = arm_start(scenario)  # the start configuration exactly as `run` solves it
    cam = scenario.camera
    paths = render_views(
        scenario.plant.robot,
        q_start,
        T_world_target,
        scenario.target.side_m,
        cam.fovy_deg,
        cam.width_px,
        cam.height_px,
        args.out,
        pretty=args.pretty,
    )
    for path in paths:
        print(f"wrote {path}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="render the wrist camera and an outside view at the start configuration",
        description="Render the wrist camera image and an outside view of an arm scenario at its start configuration.",
    )
    p.add_argument("scenario", help="an arm scenario name or a path to a .toml file")
    p.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="folder for <robot>_wrist.png and <robot>_outside.png (created; both replaced on every render, "
        "other files left alone)",
    )
    p.add_argument("--pretty", action="store_true", help="shadows and multisampling (slow on a software rasteriser)")
    p.set_defaults(func=_cmd_render)
