"""The files vsredund ships inside its package, ``vsredund/data/``: the bundled scenarios, the bundled sweep
specs and the robot models.

They are found through :mod:`importlib.resources`, so a checkout, an editable install and a wheel installed in
any prefix read the same files, and nothing walks up from ``__file__`` to guess where a repository is.
MuJoCo and the TOML loaders open them by path, so the package must live on the file system (any pip install
does; a zip import would not): anything else is reported as a broken installation.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from vsredund.errors import ModelError, ScenarioError, VsredundError

_PACKAGE = "vsredund"
_DATA = "data"
_SCENARIOS = "scenarios"
_SWEEPS = "sweeps"
_MODELS = "models"
ROBOT_FILE = "robot.toml"  # one per robot folder under models/
DEFAULT_SCENE = "scene.xml"  # models/scene.xml: the environment of a robot folder without a scene.xml


def package_dir() -> Path:
    """The directory of the imported ``vsredund`` package (``…/site-packages/vsredund`` or ``src/vsredund``)."""
    root = resources.files(_PACKAGE)
    if not isinstance(root, Path):
        raise VsredundError(
            f"vsredund is imported from {root}, not from a directory; reinstall it with pip (its data files "
            "are opened by path)"
        )
    return root


def _data_subdir(name: str, error: type[VsredundError]) -> Path:
    path = package_dir() / _DATA / name
    if not path.is_dir():
        raise error(f"vsredund's package data {path} is missing: the installation is incomplete, reinstall vsredund")
    return path


def bundled_scenarios_dir() -> Path:
    """``vsredund/data/scenarios/``: one TOML file per bundled scenario, named after it."""
    return _data_subdir(_SCENARIOS, ScenarioError)


def bundled_scenario_paths() -> dict[str, Path]:
    """{scenario name (file stem): path} of the bundled scenarios, sorted by name."""
    return {p.stem: p for p in sorted(bundled_scenarios_dir().glob("*.toml"))}


def bundled_sweeps_dir() -> Path:
    """``vsredund/data/sweeps/``: one sweep spec (TOML) per bundled sweep, named after it."""
    return _data_subdir(_SWEEPS, VsredundError)


def bundled_sweep_paths() -> dict[str, Path]:
    """{sweep name (file stem): path} of the bundled sweep specs, sorted by name."""
    return {p.stem: p for p in sorted(bundled_sweeps_dir().glob("*.toml"))}


def models_dir() -> Path:
    """``vsredund/data/models/``: per robot, ``robot.toml`` (URDF, flange, camera mount, home) and its scene."""
    return _data_subdir(_MODELS, ModelError)


def available_robots() -> list[str]:
    """Names of the bundled robots (each a folder of models/ holding robot.toml)."""
    return sorted(p.parent.name for p in models_dir().glob(f"*/{ROBOT_FILE}"))


def default_scene() -> Path:
    """``models/scene.xml``: floor, lights, target board and outside camera, for a robot without its own."""
    return models_dir() / DEFAULT_SCENE


def robot_file(name: str) -> Path:
    """The bundled ``models/<name>/robot.toml``; ModelError naming the available robots if there is none."""
    path = models_dir() / name / ROBOT_FILE
    if not path.is_file():
        raise ModelError(f"unknown robot {name!r}; available: {', '.join(available_robots())}")
    return path


def source_checkout() -> Path | None:
    """The repository root when vsredund is imported from its checkout (``<root>/src/vsredund``, as with
    ``pip install -e .`` or ``PYTHONPATH=src``), else None (a wheel installed into site-packages)."""
    package = package_dir()
    root = package.parent.parent
    if package.parent.name == "src" and (root / "pyproject.toml").is_file():
        return root
    return None
