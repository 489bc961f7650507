"""Which scenarios to check: names or paths resolved, loaded and paired with their golden files."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vsredund.check.golden import GoldenError, golden_dir, load_golden
from vsredund.check.policy import scenario_kind
from vsredund.config import Scenario, load_scenario, resolve_scenario, scenario_paths


@dataclass(frozen=True)
class Target:
    name: str
    path: Path
    plant: str
    kind: str  # from the scenario file; a run producing rendered-only metrics also counts as rendered
    tolerance: float
    golden_path: Path
    golden: dict[str, Any] | None
    scenario: Scenario = field(repr=False, compare=False)
    bundled_as: str | None = None  # the bundled name that selects this very file, None for a user's own file

    @property
    def quick(self) -> bool:
        return self.plant == "free-camera" or bool(self.golden and self.golden.get("quick"))


def select_targets(names: Iterable[str], *, quick: bool = False, golden: Path | None = None) -> list[Target]:
    """Scenarios to check: `names` (bundled names or .toml paths; all bundled ones when empty), loaded and
    paired with their golden files. ``quick`` keeps the quick subset: every free-camera scenario plus those
    whose golden file says ``"quick": true``. Raises ScenarioError/GoldenError (bad input) before any run."""
    gdir = golden or golden_dir()
    names = list(names)
    bundled = scenario_paths()
    bundled_names = {p.resolve(): stem for stem, p in bundled.items()}
    paths = [resolve_scenario(n) for n in names] if names else list(bundled.values())
    targets: list[Target] = []
    seen: dict[str, Path] = {}
    for path in paths:
        scenario = load_scenario(path)
        name = scenario.name  # its `name` key, else the file stem (an edited copy that keeps the name is that run)
        if name in seen:
            if seen[name].resolve() == path.resolve():
                continue
            raise GoldenError(
                f"two scenario files are called {name!r} ({seen[name]} and {path}); "
                "golden files are keyed by scenario name, so check them separately"
            )
        seen[name] = path
        gpath = gdir / f"{name}.json"
        targets.append(
            Target(
                name,
                path,
                scenario.plant.value,
                scenario_kind(scenario),
                scenario.tolerance,
                gpath,
                load_golden(gpath, name),
                scenario,
                bundled_names.get(path.resolve()),
            )
        )
    return [t for t in targets if t.quick] if quick else targets
