"""`vsredund render SCENARIO --out DIR [--pretty]`: the wrist image and an outside view at the start."""

from __future__ import annotations

import argparse
from pathlib import Path

from vsredund.cli_util import EXIT_OK, EXIT_USAGE

__all__ = ["ORDER", "register"]

ORDER = 10


def _cmd_render(args: argparse.Namespace) -> int:
    from vsredund.build import build_loop
    from vsredund.scenario import load_scenario, resolve_scenario

    scenario = load_scenario(resolve_scenario(args.scenario))
    if scenario.plant == "free-camera":
        print(f"vsredund: error: {scenario.name} is a free-camera scenario: there is no scene to render")
        return EXIT_USAGE
    from vsredund.sim.mujoco import render_views

    plant = build_loop(scenario).plant  # solves the start configuration exactly as `run` does
    paths = render_views(
        scenario.plant,
        plant.q,  # type: ignore[attr-defined]
        plant.T_world_target,  # type: ignore[attr-defined]
        scenario.target_side_m,
        scenario.fovy_deg,
        scenario.width_px,
        scenario.height_px,
        args.out,
        pretty=args.pretty,
    )
    for path in paths:
        print(f"wrote {path}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render the wrist camera and an outside view at the start configuration")
    p.add_argument("scenario", help="an arm scenario name or a path to a .toml file")
    p.add_argument("--out", type=Path, required=True, help="folder for the PNG files")
    p.add_argument("--pretty", action="store_true", help="shadows and multisampling (slow on a software rasteriser)")
    p.set_defaults(func=_cmd_render)
