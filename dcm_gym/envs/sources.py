"""Where the VRP placement environment draws its scenarios from, and their per-scenario cache.

A source is either a fixed list (named scenarios, scenario files or :class:`Scenario`
objects) or the seeded random generator of :mod:`dcm_gym.scenarios`, restricted to its
training or held-out split. Every draw uses the generator passed in (the environment's
``self.np_random``), so seeded resets are reproducible.

Loading a scenario, finding its rest VRPs (36) and precomputing its cost model (38) take far
longer than one environment step, so :func:`prepared` keeps them in a process-wide LRU cache
keyed by the scenario's identity.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from dcm_gym._validation import short
from dcm_gym.errors import InvalidArgumentError, ScenarioError
from dcm_gym.planning.scene import (
    PreparedScenario,
    clear_cache,
    prepared,
    rekeyed,
    scenario_key,
)
from dcm_gym.planning.scene import constant as _constant

__all__ = [
    "SPLITS",
    "ScenarioSource",
    "FixedSource",
    "GeneratedSource",
    "make_source",
    "prepare_scenario",
    "scenario_key",
    "PreparedScenario",
    "prepared",
    "clear_cache",
]

#: Names of the seeded generator's splits accepted as a ``scenario`` argument.
SPLITS = ("training", "held_out")


class ScenarioSource:
    """Base class: draws a scenario (key and builder) with a numpy generator."""

    def draw(self, rng: np.random.Generator) -> tuple[str, Callable[[], object]]:
        """Return the key and builder of the next episode's scenario."""
        raise NotImplementedError

    def describe(self) -> str:
        """Short human-readable description used in ``repr`` and reports."""
        raise NotImplementedError

    @property
    def size(self) -> int:
        """Number of distinct scenarios the source draws from (2 when unknown)."""
        return 2


class FixedSource(ScenarioSource):
    """Uniform draws from a fixed list of scenarios (names, file paths or Scenario objects).

    Args:
        items: non-empty list; names and paths are checked at construction.

    Raises:
        ScenarioError: an unknown name or unreadable file.
        InvalidArgumentError: an empty list.
    """

    def __init__(self, items: Sequence[object]) -> None:
        from dcm_gym import scenarios

        if len(items) == 0:
            raise InvalidArgumentError("scenario: the list of scenarios is empty")
        self._entries: list[tuple[str, Callable[[], object]]] = []
        for item in items:
            if isinstance(item, str):
                self._entries.append((f"name:{item}", _constant(_load(item))))
            elif hasattr(item, "waypoint_stances") and hasattr(item, "stances"):
                self._entries.append((scenario_key(item), _constant(item)))
            else:
                raise InvalidArgumentError(
                    f"scenario: expected a scenario name, path or Scenario, got "
                    f"{type(item).__name__}; known names: {scenarios.names()}"
                )
        self._names = [str(getattr(builder(), "name", key)) for key, builder in self._entries]

    def draw(self, rng: np.random.Generator) -> tuple[str, Callable[[], object]]:
        """Pick one scenario uniformly (no draw from ``rng`` for a single scenario)."""
        if len(self._entries) == 1:
            return self._entries[0]
        return self._entries[int(rng.integers(len(self._entries)))]

    def describe(self) -> str:
        """The scenario names."""
        return ", ".join(self._names)

    @property
    def size(self) -> int:
        """Number of scenarios in the list."""
        return len(self._entries)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        # An unpickled Scenario object is a new object: key it by its own id.
        self._entries = [(rekeyed(key, build), build) for key, build in self._entries]


class GeneratedSource(ScenarioSource):
    """Draws from a finite pool of the seeded generator's training or held-out split.

    Args:
        split: ``"training"`` or ``"held_out"``.
        pool_size: number of distinct scenarios in the pool (indices 0 .. pool_size - 1 of the
            split).
        seed: first seed of the split (``dcm_gym.scenarios.training_seeds`` /
            ``held_out_seeds``); pool index ``k`` is generator seed ``seed + k`` of the split.
        generator_kwargs: keyword arguments of ``dcm_gym.scenarios.generate`` (terrain tilt,
            step height, number of steps, ...).
    """

    def __init__(
        self,
        split: str,
        pool_size: int,
        seed: int = 0,
        generator_kwargs: dict[str, Any] | None = None,
    ) -> None:
        if split not in SPLITS:
            raise ScenarioError(f"scenario: unknown split {split!r}; expected one of {SPLITS}")
        if int(pool_size) < 1:
            raise InvalidArgumentError(f"n_scenarios: must be >= 1, got {pool_size}")
        self.split = split
        self.pool_size = int(pool_size)
        self.seed = int(seed)
        self.generator_kwargs = dict(generator_kwargs or {})
        self._suffix = (
            "" if not self.generator_kwargs else repr(sorted(self.generator_kwargs.items()))
        )

    def draw(self, rng: np.random.Generator) -> tuple[str, Callable[[], object]]:
        """Pick one pool index uniformly."""
        index = int(rng.integers(self.pool_size))
        return self.entry(index)

    def entry(self, index: int) -> tuple[str, Callable[[], object]]:
        """Key and builder of the pool's scenario ``index`` (0-based)."""
        from dcm_gym import scenarios

        seeds = scenarios.training_seeds if self.split == "training" else scenarios.held_out_seeds
        generator_seed = seeds(1, self.seed + int(index))[0]
        return (
            f"random-{generator_seed}{self._suffix}",
            functools.partial(scenarios.generate, generator_seed, **self.generator_kwargs),
        )

    @property
    def size(self) -> int:
        """The pool size."""
        return self.pool_size

    def describe(self) -> str:
        """Split, pool size and seed."""
        return f"{self.split} split ({self.pool_size} scenarios, seed {self.seed})"


def make_source(
    scenario: object,
    n_scenarios: int | None = None,
    split_seed: int = 0,
    generator_kwargs: dict[str, Any] | None = None,
) -> ScenarioSource:
    """Build the source of the ``scenario`` environment argument.

    Args:
        scenario: a scenario name or path, a Scenario, a list of those, or ``"training"`` /
            ``"held_out"`` for the seeded generator's splits, or a ready :class:`ScenarioSource`.
        n_scenarios: pool size of a generator split (default 1000); ignored otherwise.
        split_seed: seed of the generator split.
        generator_kwargs: keyword arguments of ``dcm_gym.scenarios.generate`` for the splits.

    Returns:
        The :class:`ScenarioSource`.

    Raises:
        ScenarioError: unknown scenario name or split.
    """
    if isinstance(scenario, ScenarioSource):
        return scenario
    if isinstance(scenario, str) and scenario in SPLITS:
        pool = 1000 if n_scenarios is None else n_scenarios
        return GeneratedSource(scenario, pool, split_seed, generator_kwargs)
    if isinstance(scenario, (list, tuple)):
        return FixedSource(list(scenario))
    return FixedSource([scenario])


def prepare_scenario(scenario: object) -> PreparedScenario:
    """The prepared form (rest VRPs (36), cost model (38)) of one scenario, from the cache.

    Args:
        scenario: a scenario name or YAML path, a Scenario, or a :class:`PreparedScenario`
            (returned unchanged).

    Returns:
        The :class:`PreparedScenario` the environment uses for that scenario.

    Raises:
        ScenarioError: unknown name or unreadable file.
        InvalidArgumentError: a split name, a list or anything else than one scenario.
    """
    if isinstance(scenario, PreparedScenario):
        return scenario
    if isinstance(scenario, str | ScenarioSource | list | tuple) and (
        not isinstance(scenario, str) or scenario in SPLITS
    ):
        raise InvalidArgumentError(
            f"scenario: expected one scenario name, path or Scenario, got {short(scenario)}"
        )
    key, build = FixedSource([scenario]).draw(np.random.default_rng(0))
    return prepared(key, build)


def _load(name: str) -> object:
    from dcm_gym import scenarios

    try:
        return scenarios.load(name)
    except ScenarioError:
        raise
    except (FileNotFoundError, KeyError, ValueError) as exc:
        raise ScenarioError(
            f"scenario: unknown scenario {name!r} ({exc}); known names: {scenarios.names()}"
        ) from None
