"""Named benchmark suites of scenes: ``easy``, ``standard`` and ``hard``.

A suite is a list of scene references chosen once (by ``benchmarks/make_suites.py``) and
shipped in ``dcm_gym/scenarios/data/suites/<name>.yaml``, so it never drifts with the
generator's defaults or with the machine it runs on. Each entry names how the scene is made:

- ``{generator: SEED}``: :func:`dcm_gym.scenarios.generate` of that seed (the kind of scene
  the shipped policy trains on);
- ``{family: NAME, seed: SEED}``: :func:`dcm_gym.scenarios.families.family_scene`.

Every entry also records the facts it was chosen on: ``n`` (waypoints), ``g_ini``
(g(V_ini), always > 0: a scene that starts feasible measures nothing) and ``g_nm`` (g after
Nelder-Mead, 200 iterations, from V_ini). The suites:

- ``easy``: held-out generator scenes that Nelder-Mead-200 solves (``g_nm == 0``);
- ``standard``: 4 scenes of every family and 8 generator scenes (held-out seeds, the first
  with g(V_ini) > 0), whatever Nelder-Mead-200 reaches on them;
- ``hard``: family scenes where Nelder-Mead-200 leaves ``g_nm > 0``.

All seeds lie in the held-out range (``>= HELD_OUT_SEED_START``) of the generator, and family
seeds in the same range, so training pools (low seeds) never contain a suite scene.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

import yaml

from dcm_gym.errors import ScenarioError
from dcm_gym.scenarios.families import FAMILIES, family_scene
from dcm_gym.scenarios.generator import generate
from dcm_gym.scenarios.scenario import Scenario

__all__ = ["SUITES", "suite", "suite_entries", "entry_scene", "entry_key"]

SUITES = ("easy", "standard", "hard")
"""Names of the shipped suites."""


def _suite_text(name: str) -> str:
    path = resources.files("dcm_gym.scenarios") / "data" / "suites" / f"{name}.yaml"
    return path.read_text()


@lru_cache(maxsize=8)
def _entries(name: str) -> tuple[dict, ...]:
    data = yaml.safe_load(_suite_text(name))
    if not isinstance(data, dict) or not isinstance(data.get("scenes"), list):
        raise ScenarioError(f"suite {name!r}: the shipped file has no 'scenes' list")
    entries = []
    for k, entry in enumerate(data["scenes"]):
        if not isinstance(entry, dict) or not ("generator" in entry or "family" in entry):
            raise ScenarioError(f"suite {name!r}: scenes[{k}] names no generator seed or family")
        entries.append(dict(entry))
    return tuple(entries)


def _check_name(name) -> str:
    if not isinstance(name, str) or name not in SUITES:
        raise ScenarioError(f"name: unknown suite {name!r}; the suites are {SUITES}")
    return name


def suite_entries(name: str) -> list[dict]:
    """The shipped entries of a suite (scene reference plus ``n``, ``g_ini``, ``g_nm``).

    Args:
        name: one of :data:`SUITES`.

    Raises:
        ScenarioError: unknown suite name.
    """
    return [dict(e) for e in _entries(_check_name(name))]


def entry_key(entry: dict) -> str:
    """The scene name of a suite entry: ``random-<seed>`` or ``<family>-<seed>``."""
    if "generator" in entry:
        return f"random-{int(entry['generator'])}"
    return f"{entry['family']}-{int(entry['seed'])}"


def entry_scene(entry: dict) -> Scenario:
    """Build the scene of one suite entry.

    Raises:
        ScenarioError: the entry names an unknown family or no seed.
    """
    if "generator" in entry:
        return generate(int(entry["generator"]))
    family = entry.get("family")
    if family not in FAMILIES:
        raise ScenarioError(f"suite entry: unknown family {family!r}; families are {FAMILIES}")
    if "seed" not in entry:
        raise ScenarioError(f"suite entry {entry!r}: no seed")
    return family_scene(family, int(entry["seed"]))


def suite(name: str) -> list[Scenario]:
    """The scenes of a named suite, in the shipped order.

    Args:
        name: ``"easy"``, ``"standard"`` or ``"hard"``.

    Returns:
        One validated :class:`Scenario` per entry of the shipped suite file.

    Raises:
        ScenarioError: unknown suite name.
    """
    return [entry_scene(e) for e in _entries(_check_name(name))]
