"""Which scenes are training, development and report scenes, declared in one place.

Generated walks (:func:`~dcm_gym.scenarios.generate`, scene ``random-<seed>``) and family scenes
(:func:`~dcm_gym.scenarios.family_scene`, scene ``<family>-<seed>``) split by seed:

- **training**: seeds in ``[0, HELD_OUT_SEED_START)``. Training pools, demonstrations,
  parameter searches and most test fixtures draw from here.
- **development**: held-out seeds that were looked at while the controller, the duration
  planner and the placement methods were debugged and tuned, listed in
  :data:`DEVELOPMENT_SEEDS` (generator) and :data:`DEVELOPMENT_FAMILY_SEEDS` (every family):

  - generator seeds 1,000,000-1,000,049: the held-out comparison of ``dcm-gym evaluate``
    (``scenarios.held_out(50)``), on whose rollouts the controller and planner were debugged
    (commit messages name random-1000025, -1000027, -1000032, -1000038, -1000041, -1000042;
    the sim tests pin some of them);
  - generator seeds 1,000,100-1,000,141 and 1,005,100-1,005,110: the candidates that
    ``benchmarks/make_suites.py`` drew for the ``easy`` and ``standard`` suites;
  - generator seeds 1,001,000-1,001,019: the evaluation env that selected the shipped
    policy's checkpoint (``split_seed: 1000`` in its config);
  - family seeds 1,000,000-1,000,003 and 1,001,000-1,001,004: the family scenes of the
    ``standard`` and ``hard`` suites (margin descent was developed on ``hard``; the best-known
    g of every suite scene was searched for).

  - generator seeds of the report range that a report or an issue named (a failure looked
    at, or a scene an issue measured): :data:`NAMED_REPORT_SEEDS`. A scene named once is
    development from then on; later report draws skip it.

  Every suite scene is a development scene: suite figures are development figures.
- **report**: seeds from :data:`REPORT_SEED_START` on, never used in development. A benchmark
  that claims a result on unseen scenes draws them with :func:`report_seeds` (generator) or
  from ``REPORT_SEED_START`` on (families), and no test fixture uses one
  (``tests/test_development_split.py`` scans the tests).

The remaining held-out seeds (neither development nor report) are held out and unused.
"""

from __future__ import annotations

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.scenarios.families import FAMILIES
from dcm_gym.scenarios.generator import HELD_OUT_SEED_START, _check_int

__all__ = [
    "DEVELOPMENT_FAMILY_SEEDS",
    "DEVELOPMENT_SEEDS",
    "NAMED_REPORT_SEEDS",
    "REPORT_SEED_START",
    "SPLIT_NAMES",
    "is_development",
    "report_seeds",
    "split_of",
]

NAMED_REPORT_SEEDS: frozenset[int] = frozenset(
    [
        # issue 20's measurements on scenes no commit had named
        *range(5_000_000, 5_000_010),
        *range(7_000_000, 7_000_012),
        # the failures that benchmarks/RESULTS.md names, per fresh draw (seed offset)
        1_740_007,  # 40000
        1_740_009,
        1_750_005,  # 50000
        1_750_039,
        1_760_001,  # 60000
        1_760_007,
        1_760_010,
        1_760_019,
        1_760_027,
        1_760_036,
        1_760_044,
        1_760_045,
        1_760_047,
        1_770_001,  # 70000
        1_770_011,
        1_770_030,
        1_770_036,
        1_770_039,
        1_770_043,
        1_780_001,  # 80000
        1_780_008,
        1_780_011,
        1_780_012,
        1_780_015,
        1_780_022,
        1_780_023,
        1_780_029,
        1_780_030,
        1_780_038,
        1_780_039,
        1_780_046,
        1_780_047,
        1_780_048,
        1_790_002,  # 90000
        1_790_011,
        1_790_014,
        1_790_017,
        1_790_020,
        1_790_025,
        1_790_026,
        1_790_030,
        1_790_033,
        1_790_038,
        1_790_045,
        1_790_049,
        1_800_023,  # 100000
        1_800_024,
        1_800_034,
        1_800_043,
        1_800_044,
        1_800_047,
        1_810_004,  # 110000
        1_810_008,
        1_810_018,
        1_810_024,
        1_810_026,
        1_810_028,
        1_810_044,
        1_810_047,
        1_820_005,  # 120000
        1_820_012,
        1_820_022,
        1_820_024,
        1_820_027,
        1_820_030,
        1_820_042,
        1_820_043,
        1_820_046,
    ]
)
"""Report-range generator seeds that a report or an issue named: development from then on."""

DEVELOPMENT_SEEDS: frozenset[int] = frozenset(
    [
        *range(HELD_OUT_SEED_START, HELD_OUT_SEED_START + 50),
        *range(HELD_OUT_SEED_START + 100, HELD_OUT_SEED_START + 142),
        *range(HELD_OUT_SEED_START + 1000, HELD_OUT_SEED_START + 1020),
        *range(HELD_OUT_SEED_START + 5100, HELD_OUT_SEED_START + 5111),
        *NAMED_REPORT_SEEDS,
    ]
)
"""Generator seeds of the development split (``random-<seed>`` scenes)."""

DEVELOPMENT_FAMILY_SEEDS: frozenset[int] = frozenset(
    [
        *range(HELD_OUT_SEED_START, HELD_OUT_SEED_START + 4),
        *range(HELD_OUT_SEED_START + 1000, HELD_OUT_SEED_START + 1005),
    ]
)
"""Family seeds of the development split (``<family>-<seed>`` scenes, every family)."""

REPORT_SEED_START = 1_700_000
"""First seed (generator and family) of the report split: scenes no commit was tuned on."""

SPLIT_NAMES = ("training", "development", "held_out", "report", "shipped")
"""What :func:`split_of` returns."""


def report_seeds(count: int, seed: int = 0) -> list[int]:
    """Seeds of the report split: ``REPORT_SEED_START + seed + k`` for k < count.

    Args:
        count: number of seeds, >= 1.
        seed: offset into the report range, >= 0.

    Returns:
        ``count`` consecutive seeds, none of them a training or development seed.
    """
    count = _check_int("count", count, 1)
    seed = _check_int("seed", seed, 0)
    seeds, candidate = [], REPORT_SEED_START + seed
    while len(seeds) < count:  # the named ones are development now: skipped
        if candidate not in DEVELOPMENT_SEEDS:
            seeds.append(candidate)
        candidate += 1
    return seeds


def _parse(name: str) -> tuple[str, int] | None:
    """``("random", seed)`` or ``(family, seed)`` of a generated scene name, else None."""
    head, _, tail = name.rpartition("-")
    if not tail.isdigit() or not tail.isascii():
        return None
    if head == "random" or head in FAMILIES:
        return head, int(tail)
    return None


def split_of(scene) -> str:
    """The split of a scene: one of :data:`SPLIT_NAMES`.

    Args:
        scene: a :class:`~dcm_gym.scenarios.Scenario` or a scene name (``"random-1000032"``,
            ``"ramp-3"``, ``"toro_hemisphere"``).

    Returns:
        ``"training"`` (seed below ``HELD_OUT_SEED_START``), ``"development"`` (in
        :data:`DEVELOPMENT_SEEDS` / :data:`DEVELOPMENT_FAMILY_SEEDS`), ``"report"`` (seed at or
        above :data:`REPORT_SEED_START`), ``"held_out"`` (any other held-out seed) or
        ``"shipped"`` (a named scene of ``dcm_gym/scenarios/data`` or any other name that no
        seeded generator makes, variants included).

    Raises:
        InvalidArgumentError: ``scene`` is neither a name nor a scenario.
    """
    name = getattr(scene, "name", scene)
    if not isinstance(name, str):
        raise InvalidArgumentError(
            f"scene: expected a Scenario or a scene name, got {type(scene).__name__}"
        )
    parsed = _parse(name)
    if parsed is None:
        return "shipped"
    kind, seed = parsed
    if seed < HELD_OUT_SEED_START:
        return "training"
    development = DEVELOPMENT_SEEDS if kind == "random" else DEVELOPMENT_FAMILY_SEEDS
    if seed in development:
        return "development"
    return "report" if seed >= REPORT_SEED_START else "held_out"


def is_development(scene) -> bool:
    """Whether a scene (or scene name) is in the development split (see :func:`split_of`)."""
    return split_of(scene) == "development"
