"""Scenario files (TOML) as validated, frozen dataclasses.

Every key is declared once in :data:`SCHEMA` with its type, default and meaning, so that an unknown
key, a wrong type or an out-of-range value is reported when the file is loaded (naming the file, the
key and what is expected), never halfway through a run. ``vsredund list`` and the README's format
section are generated from the same table.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vsredund import resources
from vsredund.control.controller import ControllerConfig, Law, Projector
from vsredund.control.gains import GainSchedule
from vsredund.errors import ScenarioError
from vsredund.vision.features import DepthMode

PLANTS = ("free-camera", "panda", "ur5")
DEPTH_ESTIMATED = "estimated"  # [controller] depth: Z from the pose estimated on the image (not a DepthMode)
ARM_PLANTS = ("panda", "ur5")

_REQUIRED = object()


@dataclass(frozen=True)
class Key:
    kind: str  # "str", "float", "int", "bool", "vec6", "vec", "choice"
    default: Any
    doc: str
    choices: tuple[str, ...] = ()
    positive: bool = False


def _k(kind: str, default: Any, doc: str, **kw: Any) -> Key:
    return Key(kind, default, doc, **kw)


SCHEMA: dict[str, dict[str, Key]] = {
    "": {
        "name": _k("str", _REQUIRED, "scenario name (the file stem by convention)"),
        "description": _k("str", "", "one line shown by `vsredund list`"),
        "plant": _k("choice", _REQUIRED, "what is servoed", choices=PLANTS),
        "dt": _k("float", 0.04, "control period [s]", positive=True),
        "max_iterations": _k("int", 1500, "iteration budget", positive=True),
        "tolerance": _k("float", 1e-4, "converged once ||e|| < tolerance", positive=True),
        "max_linear_speed": _k(
            "float", None, "optional saturation of ||v|| [m/s], scales the whole twist", positive=True
        ),
        "max_angular_speed": _k(
            "float", None, "optional saturation of ||w|| [deg/s], scales the whole twist", positive=True
        ),
    },
    "target": {
        "side": _k("float", 0.2, "side of the square target [m]", positive=True),
        "pose": _k("vec6", None, "arms: target pose in the world frame (t [m], theta-u [deg])"),
    },
    "camera": {
        "start": _k("vec6", _REQUIRED, "initial target pose in the camera frame (t [m], theta-u [deg])"),
        "goal": _k("vec6", _REQUIRED, "desired target pose in the camera frame (t [m], theta-u [deg])"),
        "fovy": _k("float", 60.0, "arms: vertical field of view [deg]", positive=True),
        "width": _k("int", 320, "arms: image width [px]", positive=True),
        "height": _k("int", 240, "arms: image height [px]", positive=True),
    },
    "controller": {
        "law": _k("choice", "classic", "main-task law: eq 2, eq 10, eq 27", choices=tuple(x.value for x in Law)),
        "projector": _k(
            "choice",
            "switched",
            "P_e (eq 2), P_||e|| (eq 9), P_lambda (eq 24)",
            choices=tuple(x.value for x in Projector),
        ),
        "gain": _k("float", 0.5, "lambda, or lambda_0 for the schedules [1/s]", positive=True),
        "gain_schedule": _k(
            "choice",
            "constant",
            "lambda, lambda_0 ||e|| (Fig. 2d), lambda_0 beta (eq 30)",
            choices=tuple(x.value for x in GainSchedule),
        ),
        "e0": _k("float", 0.1, "switching ends: lambda-bar = 0 below (eq 25)"),
        "e1": _k("float", 0.3, "switching starts: lambda-bar = 1 above (eq 25)"),
        "depth": _k(
            "choice",
            "current",
            "interaction matrix: L(s,Z), L(s*,Z*), their mean, or L(s,Z^) with Z^ from the square's pose "
            "estimated from the detected corners (estimated: rendered features only)",
            choices=(*(x.value for x in DepthMode), DEPTH_ESTIMATED),
        ),
    },
    "robot": {
        "seed": _k("vec", None, "arms: IK seed for the start configuration [rad] (default: the model's home)"),
        "start_joints": _k("vec", None, "arms: start configuration [rad] instead of IK from [camera] start"),
        "mode": _k(
            "choice",
            "kinematic",
            "arms: integrate q exactly, or MuJoCo physics with velocity servos",
            choices=("kinematic", "dynamic"),
        ),
    },
    "vision": {
        "features": _k(
            "choice",
            "rendered",
            "arms: features from the rendered wrist image (OpenCV corners) or the analytic projection",
            choices=("rendered", "analytic"),
        ),
        "desired": _k(
            "choice",
            "analytic",
            "s*: projection of [camera] goal, or taught: detected in the image rendered at the goal (IK)",
            choices=("analytic", "taught"),
        ),
        "noise_px_std": _k("float", 0.0, "rendered: Gaussian pixel noise, grey levels (0-255)"),
        "blur_px": _k("float", 0.0, "rendered: Gaussian blur sigma [px]"),
        "occluder_at": _k(
            "float", None, "rendered: time [s] at which an occluder enters the line of sight to a corner"
        ),
        "antialiasing": _k(
            "choice",
            "msaa",
            "rendered: 4x multisampling (accurate), 2x2 supersampling (faster, coarser on axis-aligned edges), none",
            choices=("msaa", "supersample", "none"),
        ),
    },
    "secondary": {
        "velocity": _k("vec6", None, "g as a constant camera twist (m/s, deg/s), camera frame"),
        "joint_velocity": _k("vec", None, "arms: g as a constant joint velocity [rad/s]"),
    },
    # Joint-limit avoidance (arms only), a secondary task added to any [secondary] ones: all g are summed
    # before projection, q̇ = q̇_main + P·(g_twist + g_joint + g_limits) (control/secondary.py).
    "joint_limits": {
        "task": _k(
            "choice",
            None,
            "arms: joint-limit avoidance: iterative (Marey & Chaumette 2010, bands) or gradient (Liegeois)",
            choices=("iterative", "gradient"),
        ),
        "rho": _k("float", 0.1, "activation band, fraction of each joint's range (0 < rho < 0.5)"),
        "rho1": _k("float", 0.3, "iterative: critical band, fraction of the activation band (0 < rho1 < 1)"),
        "lambda_tune": _k("float", 0.7, "iterative: push-back speed factor (0 < lambda_tune <= 1)"),
        "recovery_gain": _k("float", 1.0, "iterative: pull-back gain beyond the critical band [1/s]", positive=True),
        "pivot_floor": _k("float", 1e-2, "iterative: P_ii below this means the joint is not free (0 < . < 1)"),
        "max_correction": _k("float", None, "iterative: clip on each gain before projection [rad/s]", positive=True),
        "gain": _k("float", 1.0, "gradient: g = -gain * grad h [rad/s]", positive=True),
    },
}


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    path: Path | None
    plant: str
    dt_s: float
    max_iterations: int
    tolerance: float
    target_side_m: float
    target_pose_world: tuple[float, ...] | None
    start: tuple[float, ...]  # target pose in the camera frame at start (t [m], θu [deg])
    goal: tuple[float, ...]
    fovy_deg: float
    width_px: int
    height_px: int
    controller: ControllerConfig
    depth: DepthMode  # CURRENT when the file says "estimated" (then depth_estimated is True)
    secondary_twist: tuple[float, ...] | None  # (m/s, rad/s), converted from the file's deg/s
    secondary_joint_velocity: tuple[float, ...] | None
    max_linear_speed: float | None
    max_angular_speed_rad: float | None
    robot_seed: tuple[float, ...] | None = None
    robot_start_joints: tuple[float, ...] | None = None
    robot_mode: str = "kinematic"
    vision_features: str = "analytic"
    vision_noise_std_grey: float = 0.0
    vision_blur_px: float = 0.0
    vision_desired: str = "analytic"  # "analytic" | "taught"
    vision_occluder_at_s: float | None = None
    vision_antialiasing: str = "msaa"  # "msaa" | "supersample" | "none", see vision/rendered.py
    depth_estimated: bool = False  # L_s(s, Z^): the depths from the pose estimated on the detected corners
    tables: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False)  # the validated tables
    joint_limit_task: str | None = None  # [joint_limits] task: "iterative", "gradient" or None
    joint_limit_params: dict[str, float] = field(default_factory=dict)  # its validated keys (rho, ...)


def _where(source: str, table: str, key: str) -> str:
    return f"{source}: {'[' + table + '] ' if table else ''}{key}"


def _check_value(source: str, table: str, key: str, spec: Key, value: Any) -> Any:
    where = _where(source, table, key)
    kind = spec.kind
    if kind == "str":
        if not isinstance(value, str):
            raise ScenarioError(f"{where} must be a string, got {value!r}")
        return value
    if kind == "choice":
        if value not in spec.choices:
            raise ScenarioError(f"{where} = {value!r} is not one of {', '.join(repr(c) for c in spec.choices)}")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(f"{where} must be true or false, got {value!r}")
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where} must be an integer, got {value!r}")
        if spec.positive and value <= 0:
            raise ScenarioError(f"{where} must be > 0, got {value}")
        return value
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ScenarioError(f"{where} must be a finite number, got {value!r}")
        if spec.positive and value <= 0:
            raise ScenarioError(f"{where} must be > 0, got {value}")
        return float(value)
    if kind in ("vec6", "vec"):
        ok = isinstance(value, list) and all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value
        )
        if not ok or (kind == "vec6" and len(value) != 6) or len(value) == 0:
            what = "a list of 6 finite numbers" if kind == "vec6" else "a non-empty list of finite numbers"
            raise ScenarioError(f"{where} must be {what}, got {value!r}")
        return tuple(float(v) for v in value)
    raise AssertionError(kind)


def validate_tables(
    raw: dict[str, Any], source: str, schema: dict[str, dict[str, Key]] = SCHEMA
) -> dict[str, dict[str, Any]]:
    """Check every table and key against `schema`; fill defaults. Returns {table: {key: value}}."""
    top = {k: v for k, v in raw.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in raw.items() if isinstance(v, dict)}
    out: dict[str, dict[str, Any]] = {}
    for table, given in [("", top), *tables.items()]:
        if table not in schema:
            known = ", ".join(f"[{t}]" for t in schema if t)
            raise ScenarioError(f"{source}: unknown table [{table}] (known tables: {known})")
        specs = schema[table]
        for key in given:
            if key not in specs:
                raise ScenarioError(f"{_where(source, table, key)}: unknown key (known keys: {', '.join(specs)})")
    for table, specs in schema.items():
        given = top if table == "" else tables.get(table, {})
        values: dict[str, Any] = {}
        for key, spec in specs.items():
            if key in given:
                values[key] = _check_value(source, table, key, spec, given[key])
            elif spec.default is _REQUIRED:
                raise ScenarioError(f"{_where(source, table, key)} is required ({spec.doc})")
            else:
                values[key] = spec.default
        out[table] = values
    return out


def parse_scenario(raw: dict[str, Any], source: str, path: Path | None = None) -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML document; `source` names it in error messages."""
    t = validate_tables(raw, source)
    top, target, camera, ctrl, sec = t[""], t["target"], t["camera"], t["controller"], t["secondary"]
    try:
        controller = ControllerConfig(
            law=Law(ctrl["law"]),
            projector=Projector(ctrl["projector"]),
            gain=ctrl["gain"],
            gain_schedule=GainSchedule(ctrl["gain_schedule"]),
            e0=ctrl["e0"],
            e1=ctrl["e1"],
        )
    except ValueError as exc:
        raise ScenarioError(f"{source}: [controller] {exc}") from None
    plant = top["plant"]
    for key in ("start", "goal"):
        if camera[key][2] <= 0:
            raise ScenarioError(
                f"{_where(source, 'camera', key)}: the target must be in front of the camera (tz > 0), "
                f"got {camera[key][2]}"
            )
    robot = t["robot"]
    for key in ("noise_px_std", "blur_px"):
        if t["vision"][key] < 0:
            raise ScenarioError(f"{_where(source, 'vision', key)} must be >= 0, got {t['vision'][key]}")
    if robot["seed"] is not None and robot["start_joints"] is not None:
        raise ScenarioError(f"{source}: [robot] give either seed (IK from [camera] start) or start_joints, not both")
    if plant == "free-camera":
        for table in ("robot", "vision"):
            if table in raw:
                raise ScenarioError(f"{source}: [{table}] only applies to arm plants ({', '.join(ARM_PLANTS)})")
        t["vision"]["features"] = "analytic"  # the free camera has no image: its features are the projection
        for table, key in (("secondary", "joint_velocity"), ("target", "pose")):
            if t[table][key] is not None:
                raise ScenarioError(
                    f"{_where(source, table, key)} only applies to arm plants ({', '.join(ARM_PLANTS)})"
                )
    _check_vision(t["vision"], ctrl["depth"], source)
    joint_limit_task, joint_limit_params = _joint_limits(t["joint_limits"], "joint_limits" in raw, plant, source)
    twist = sec["velocity"]
    secondary_twist = None if twist is None else (*twist[:3], *np.deg2rad(twist[3:]).tolist())
    max_ang = top["max_angular_speed"]
    return Scenario(
        name=top["name"],
        description=top["description"],
        path=path,
        plant=plant,
        dt_s=top["dt"],
        max_iterations=top["max_iterations"],
        tolerance=top["tolerance"],
        target_side_m=target["side"],
        target_pose_world=target["pose"],
        start=camera["start"],
        goal=camera["goal"],
        fovy_deg=camera["fovy"],
        width_px=camera["width"],
        height_px=camera["height"],
        controller=controller,
        depth=DepthMode.CURRENT if ctrl["depth"] == DEPTH_ESTIMATED else DepthMode(ctrl["depth"]),
        secondary_twist=secondary_twist,
        secondary_joint_velocity=sec["joint_velocity"],
        max_linear_speed=top["max_linear_speed"],
        max_angular_speed_rad=None if max_ang is None else math.radians(max_ang),
        robot_seed=robot["seed"],
        robot_start_joints=robot["start_joints"],
        robot_mode=robot["mode"],
        vision_features=t["vision"]["features"],
        vision_noise_std_grey=t["vision"]["noise_px_std"],
        vision_blur_px=t["vision"]["blur_px"],
        vision_desired=t["vision"]["desired"],
        vision_occluder_at_s=t["vision"]["occluder_at"],
        vision_antialiasing=t["vision"]["antialiasing"],
        depth_estimated=ctrl["depth"] == DEPTH_ESTIMATED,
        tables=t,
        joint_limit_task=joint_limit_task,
        joint_limit_params=joint_limit_params,
    )


def _check_vision(vision: dict[str, Any], depth: str, source: str) -> None:
    """The keys that only make sense on rendered images (a camera that sees pixels)."""
    rendered = vision["features"] == "rendered"
    needs_image = (
        (_where(source, "controller", "depth") + f" = {DEPTH_ESTIMATED!r}", depth == DEPTH_ESTIMATED),
        (_where(source, "vision", "desired") + " = 'taught'", vision["desired"] == "taught"),
        (_where(source, "vision", "occluder_at"), vision["occluder_at"] is not None),
    )
    for what, used in needs_image:
        if used and not rendered:
            raise ScenarioError(
                f"{what} needs rendered features: an arm plant with [vision] features = 'rendered' "
                "(the depth, the taught corners and the occluder come from the image)"
            )
    if vision["occluder_at"] is not None and vision["occluder_at"] < 0:
        raise ScenarioError(f"{_where(source, 'vision', 'occluder_at')} must be >= 0 s, got {vision['occluder_at']}")


# (key, low, high, high included) for the open/half-open ranges of [joint_limits]
_JOINT_LIMIT_RANGES = (
    ("rho", 0.0, 0.5, False),
    ("rho1", 0.0, 1.0, False),
    ("lambda_tune", 0.0, 1.0, True),
    ("pivot_floor", 0.0, 1.0, False),
)


def _joint_limits(jl: dict[str, Any], given: bool, plant: str, source: str) -> tuple[str | None, dict[str, float]]:
    """The [joint_limits] task and its parameters, range-checked here so that errors name the file."""
    if not given:
        return None, {}
    if plant not in ARM_PLANTS:
        raise ScenarioError(f"{source}: [joint_limits] only applies to arm plants ({', '.join(ARM_PLANTS)})")
    if jl["task"] is None:
        raise ScenarioError(f"{_where(source, 'joint_limits', 'task')} is required: 'iterative' or 'gradient'")
    for key, low, high, closed in _JOINT_LIMIT_RANGES:
        v = jl[key]
        if not (low < v < high or (closed and v == high)):
            bound = f"{low:g} < {key} {'<=' if closed else '<'} {high:g}"
            raise ScenarioError(f"{_where(source, 'joint_limits', key)} must satisfy {bound}, got {v}")
    params = {k: v for k, v in jl.items() if k != "task" and v is not None}
    return jl["task"], params


def load_scenario(path: Path) -> Scenario:
    """Read and validate a scenario file; every problem is a ScenarioError naming the file."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file ({exc.strerror})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from None
    return parse_scenario(raw, str(path), path)


def scenarios_dir() -> Path:
    """The bundled scenarios folder (package data, ``vsredund/data/scenarios``)."""
    return resources.bundled_scenarios_dir()


def scenario_paths(directory: Path | None = None) -> dict[str, Path]:
    """{name: path} of the ``*.toml`` files in `directory`, by default the bundled scenarios."""
    if directory is None:
        return resources.bundled_scenario_paths()
    return {p.stem: p for p in sorted(directory.glob("*.toml"))}


def resolve_scenario(name_or_path: str) -> Path:
    """A bundled scenario's name or a path to a .toml file (anywhere)."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists():
        if not candidate.is_file():
            raise ScenarioError(f"{candidate}: no such scenario file")
        return candidate
    known = scenario_paths()
    if name_or_path not in known:
        raise ScenarioError(f"unknown scenario {name_or_path!r}; `vsredund list` shows the {len(known)} bundled ones")
    return known[name_or_path]
