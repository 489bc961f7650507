"""Your own parts, named in a scenario file by import path (``"package.module:attribute"``).

Three kinds, each against the contract its built-in counterpart implements:

    [secondary] tasks = ["mypkg.tasks:keep_level"]      factory(scenario) -> SecondaryTask (joint_velocity(ctx))
    [controller] feature_task = "mypkg.features:make"   factory(scenario) -> FeatureTask (compute_error/_jacobian)
    [controller] custom = "mypkg.control:make"          factory(scenario, secondary_tasks) -> Controller (compute)

The module is imported when the loop is built (its folder must be importable: installed, or on PYTHONPATH);
a missing module or attribute is a :class:`ScenarioError` naming the scenario and the key.
"""

from __future__ import annotations

import importlib
from typing import Any

from vsredund.config import Scenario
from vsredund.errors import ScenarioError

__all__ = ["load_plugin"]


def load_plugin(scenario: Scenario, key: str, path: str) -> Any:
    """The object that `path` ("package.module:attribute") names; `key` says where the scenario names it."""
    module_name, _, attribute = path.partition(":")
    where = f"{scenario.label}: {key} = {path!r}"
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ScenarioError(f"{where}: cannot import {module_name!r} ({exc})") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise ScenarioError(f"{where}: module {module_name!r} has no attribute {attribute!r}") from None
