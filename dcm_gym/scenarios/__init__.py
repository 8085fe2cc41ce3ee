"""Scenarios of the VRP placement problem: shipped YAML files and a seeded generator.

- :func:`names` / :func:`load`: the scenarios shipped in ``dcm_gym/scenarios/data`` (also
  reachable as ``configs/scenarios`` in the repository): ``toro_hemisphere`` (the paper's
  Section VI case), ``toro_paper`` (the same at the paper's difficulty), ``flat_walk``,
  ``stairs_up`` and ``wall_support``.
- :func:`generate`, :func:`training`, :func:`held_out`: random hand-supported multi-contact
  sequences over uneven terrain, with disjoint training and held-out seed ranges.
- :func:`family_scene` (in :mod:`dcm_gym.scenarios.families`): seeded scenes of a named
  family (turning walks, stairs up and down, ramps, table and wall hands, two hands,
  stepping stones).
- :func:`suite` (in :mod:`dcm_gym.scenarios.suites`): the shipped benchmark suites ``easy``,
  ``standard`` and ``hard``.
- :func:`best_known`: the best-known g of every suite scene (``benchmarks/best_known.py``);
  :func:`best_known_entries` the whole records (status, box bound, each method's g).
- :data:`DEVELOPMENT_SEEDS`, :data:`DEVELOPMENT_FAMILY_SEEDS`, :data:`REPORT_SEED_START`,
  :func:`split_of` (in :mod:`dcm_gym.scenarios.splits`): the training, development and report
  splits of the seeded scenes.
- :func:`variants` (in :mod:`dcm_gym.scenarios.variants`): seeded random variants of a
  scenario, its contacts moved and tilted a little.
- :class:`Scenario` and the YAML schema (:mod:`dcm_gym.scenarios.scenario`).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from dcm_gym._atomic import write_text
from dcm_gym._validation import short
from dcm_gym.errors import ScenarioError
from dcm_gym.scenarios.best_known import (
    SOLVED_GAP,
    best_known,
    best_known_entries,
    best_known_waypoints,
)
from dcm_gym.scenarios.families import FAMILIES, family_scene, family_scenes
from dcm_gym.scenarios.generator import (
    HELD_OUT_SEED_START,
    generate,
    held_out,
    held_out_seeds,
    training,
    training_seeds,
)
from dcm_gym.scenarios.scenario import (
    Scenario,
    contact_frame,
    scenario_from_dict,
    scenario_from_yaml,
    scenario_to_dict,
)
from dcm_gym.scenarios.splits import (
    DEVELOPMENT_FAMILY_SEEDS,
    DEVELOPMENT_SEEDS,
    NAMED_REPORT_SEEDS,
    REPORT_SEED_START,
    is_development,
    report_seeds,
    split_of,
)
from dcm_gym.scenarios.suites import SUITES, suite
from dcm_gym.scenarios.variants import VARIANT_HELD_OUT_START, variant, variants

__all__ = [
    "DEVELOPMENT_FAMILY_SEEDS",
    "DEVELOPMENT_SEEDS",
    "NAMED_REPORT_SEEDS",
    "FAMILIES",
    "HELD_OUT_SEED_START",
    "REPORT_SEED_START",
    "SUITES",
    "Scenario",
    "SOLVED_GAP",
    "best_known",
    "best_known_entries",
    "best_known_waypoints",
    "contact_frame",
    "data_dir",
    "family_scene",
    "family_scenes",
    "generate",
    "held_out",
    "held_out_seeds",
    "is_development",
    "load",
    "names",
    "report_seeds",
    "save",
    "suite",
    "scenario_from_dict",
    "scenario_from_yaml",
    "scenario_to_dict",
    "split_of",
    "training",
    "training_seeds",
    "VARIANT_HELD_OUT_START",
    "variant",
    "variants",
]


def data_dir() -> Path:
    """Folder of the shipped scenario YAML files (inside the installed package)."""
    return Path(str(resources.files("dcm_gym.scenarios") / "data"))


def names() -> list[str]:
    """Names of the shipped scenarios, sorted."""
    return sorted(p.stem for p in data_dir().glob("*.yaml"))


def load(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or any scenario YAML file by path.

    Args:
        name_or_path: a name from :func:`names` (for example ``"toro_hemisphere"``), or a path
            to a ``.yaml`` file. ``"random-<seed>"`` returns :func:`generate` of that seed.

    Returns:
        The validated scenario. Files are parsed once per (path, modification time) and the
        same :class:`Scenario` object is returned afterwards, so the per-scenario caches of
        :mod:`dcm_gym.planning` (rest VRPs, cost model) are reused; treat it as read-only.

    Raises:
        ScenarioError: unknown name, missing file, or a malformed file (the message names
            the offending field).
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    if not isinstance(name_or_path, str | Path):
        raise ScenarioError(
            f"name_or_path: expected a scenario name or path, got {type(name_or_path).__name__}"
        )
    text = str(name_or_path)
    path = Path(text)
    if path.suffix in (".yaml", ".yml") or path.is_file():
        return _load_file(path)
    if text.startswith("random-") and text[len("random-") :].isdigit():
        return generate(int(text[len("random-") :]))
    shipped = data_dir() / f"{text}.yaml"
    if not shipped.is_file():
        raise ScenarioError(
            f"name_or_path: unknown scenario {short(text)}; shipped scenarios are {names()} "
            "(or give a path to a .yaml file, or 'random-<seed>')"
        )
    return _load_file(shipped)


def save(scenario: Scenario, path: str | Path) -> Path:
    """Write a scenario (for example a generated one) as a YAML file that :func:`load` reads.

    Args:
        scenario: the scenario.
        path: destination file (``.yaml``); parent folders are created.

    Returns:
        The path written.
    """
    import yaml

    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
    path = Path(path)
    write_text(path, yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False))  # atomic
    return path


_FILE_CACHE: dict[tuple[str, int], Scenario] = {}


def _load_file(path: Path) -> Scenario:
    if not path.is_file():
        return scenario_from_yaml(path)  # raises the not-found error
    key = (str(path.resolve()), path.stat().st_mtime_ns)
    scenario = _FILE_CACHE.get(key)
    if scenario is None:
        scenario = scenario_from_yaml(path)
        if len(_FILE_CACHE) >= 64:
            _FILE_CACHE.pop(next(iter(_FILE_CACHE)))
        _FILE_CACHE[key] = scenario
    return scenario
