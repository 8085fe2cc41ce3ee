"""The development split (dcm_gym.scenarios.splits): declared once, and the tests stay inside it.

Truths: the suite files (every suite scene is a development scene), the shipped policy's
config (its checkpoint-selection env is development), and the text of the test files: every
seeded scene a test names (``random-<seed>``, ``<family>-<seed>``, ``generate(<seed>)``,
``family_scene("<family>", <seed>)``, ``held_out(<count>, seed=<offset>)``, an env's
``scenario="held_out"`` pool, a bare held-out seed literal) must be a training or development
scene, so that no fixture uses a scene a benchmark reports on.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from dcm_gym import scenarios
from dcm_gym.errors import DcmGymError
from dcm_gym.scenarios import FAMILIES, HELD_OUT_SEED_START
from dcm_gym.scenarios.suites import SUITES, entry_key, suite_entries

TESTS = Path(__file__).resolve().parent
START = 1_000_000  # HELD_OUT_SEED_START, written out
_FAMILY = "|".join(FAMILIES)
_INT = r"(\d[\d_]*)"
PATTERNS = {
    "name": re.compile(rf"\b(random|{_FAMILY})-(\d+)\b"),
    "generate": re.compile(rf"\bgenerate\(\s*{_INT}\s*[,)]"),
    "family_scene": re.compile(rf"\bfamily_scene\(\s*\"({_FAMILY})\"\s*,\s*{_INT}\s*[,)]"),
    "held_out": re.compile(
        rf"\bheld_out(?:_seeds)?\(\s*{_INT}\s*(?:,\s*seed\s*=\s*(?:int\()?([\d_.e]+)\)?)?\s*\)"
    ),
    "env_pool": re.compile(
        r"scenario=\"held_out\"\s*,\s*n_scenarios=(\d+)(?:\s*,\s*split_seed=(\d+))?"
    ),
    "offset": re.compile(r"HELD_OUT_SEED_START\s*\+\s*(\d+)"),
    "bare": re.compile(r"(?<![\w.\-])(\d[\d_]{6,})(?![\w.])"),
}


def _int(text: str) -> int:
    return int(float(text.replace("_", "")))


def named_scenes(text: str) -> set[tuple[str, int]]:
    """``(kind, seed)`` of every seeded scene the text names; kind is "random" or a family."""
    found: set[tuple[str, int]] = set()
    for kind, seed in PATTERNS["name"].findall(text):
        found.add((kind, int(seed)))
    for seed in PATTERNS["generate"].findall(text):
        found.add(("random", _int(seed)))
    for family, seed in PATTERNS["family_scene"].findall(text):
        found.add((family, _int(seed)))
    for count, offset in PATTERNS["held_out"].findall(text):
        start = START + (_int(offset) if offset else 0)
        found |= {("random", start + k) for k in range(_int(count))}
    for count, offset in PATTERNS["env_pool"].findall(text):
        start = START + (int(offset) if offset else 0)
        found |= {("random", start + k) for k in range(int(count))}
    for offset in PATTERNS["offset"].findall(text):
        found.add(("any", START + int(offset)))
    for literal in PATTERNS["bare"].findall(text):
        value = _int(literal)
        if START <= value < 10 * START:  # a held-out seed written as a number
            found.add(("any", value))
    return found


def _allowed(kind: str, seed: int) -> bool:
    if seed < START:
        return True
    if kind == "random":
        return seed in scenarios.DEVELOPMENT_SEEDS
    if kind == "any":  # a bare number: a generator or a family seed
        return seed in scenarios.DEVELOPMENT_SEEDS | scenarios.DEVELOPMENT_FAMILY_SEEDS
    return seed in scenarios.DEVELOPMENT_FAMILY_SEEDS


def test_the_scanner_finds_every_way_a_test_names_a_scene():
    text = """
        scenarios.load("random-1000032"); "stairs_up-1001002"; "ramp-3"
        generate(17); generate(1_700_001, n_steps=2); family_scene("two_hands", 4)
        held_out(15, seed=3); held_out_seeds(1); held_out(2, seed=int(1e2))
        gym.make(ID, scenario="held_out", n_scenarios=2, split_seed=40)
        start = HELD_OUT_SEED_START + 7; SCENE_SEED = 1_800_000; "x" * 20240101
    """
    found = named_scenes(text)
    expected = {("random", 1000032), ("stairs_up", 1001002), ("ramp", 3), ("random", 17)}
    expected |= {("random", 1700001), ("two_hands", 4), ("any", 1000007), ("any", 1800000)}
    expected |= {("random", 1000000 + k) for k in range(3, 18)} | {("random", 1000100)}
    expected |= {("random", 1000101), ("random", 1000040), ("random", 1000041)}
    expected |= {("random", 1000000), ("any", 1700001)}  # held_out_seeds(1); a bare number
    assert found == expected
    refused = {(kind, seed) for kind, seed in found if not _allowed(kind, seed)}
    assert refused == {("random", 1700001), ("any", 1700001), ("any", 1800000)}


def test_every_scene_a_test_names_is_a_training_or_development_scene():
    scanned, refused = 0, []
    for path in sorted(TESTS.glob("*.py")):
        if path.name == Path(__file__).name:
            continue  # this file's examples are made up
        for kind, seed in sorted(named_scenes(path.read_text())):
            scanned += 1
            if not _allowed(kind, seed):
                refused.append(f"{path.name}: {kind}-{seed}")
    assert scanned >= 40, f"the scan found only {scanned} scenes: is it still reading the tests?"
    assert not refused, (
        "tests use scenes outside the training and development splits (pick a training "
        "scene, or add the seed to dcm_gym/scenarios/splits.py if it was used in "
        f"development): {refused}"
    )


def test_the_declared_ranges_written_out():
    # the numbers as the module docstring and README state them, not read back from the code
    generator = set(range(1_000_000, 1_000_050)) | set(range(1_000_100, 1_000_142))
    generator |= set(range(1_001_000, 1_001_020)) | set(range(1_005_100, 1_005_111))
    named = set(range(5_000_000, 5_000_010)) | set(range(7_000_000, 7_000_012))
    named |= {1_740_007, 1_740_009, 1_750_005, 1_750_039}
    named |= {1_760_001, 1_760_007, 1_760_010, 1_760_019, 1_760_027}
    named |= {1_760_036, 1_760_044, 1_760_045, 1_760_047}
    named |= {1_770_001, 1_770_011, 1_770_030, 1_770_036, 1_770_039, 1_770_043}
    named |= {1_780_001, 1_780_008, 1_780_011, 1_780_012, 1_780_015, 1_780_022, 1_780_023}
    named |= {1_780_029, 1_780_030, 1_780_038, 1_780_039, 1_780_046, 1_780_047, 1_780_048}
    named |= {1_790_002, 1_790_011, 1_790_014, 1_790_017, 1_790_020, 1_790_025}
    named |= {1_790_026, 1_790_030, 1_790_033, 1_790_038, 1_790_045, 1_790_049}
    named |= {1_800_023, 1_800_024, 1_800_034, 1_800_043, 1_800_044, 1_800_047}
    named |= {1_810_004, 1_810_008, 1_810_018, 1_810_024, 1_810_026, 1_810_028}
    named |= {1_810_044, 1_810_047}
    named |= {1_820_005, 1_820_012, 1_820_022, 1_820_024, 1_820_027, 1_820_030}
    named |= {1_820_042, 1_820_043, 1_820_046}
    assert scenarios.NAMED_REPORT_SEEDS == named
    assert scenarios.DEVELOPMENT_SEEDS == generator | named
    families = set(range(1_000_000, 1_000_004)) | set(range(1_001_000, 1_001_005))
    assert scenarios.DEVELOPMENT_FAMILY_SEEDS == families
    assert scenarios.REPORT_SEED_START == 1_700_000
    assert HELD_OUT_SEED_START == START
    assert scenarios.report_seeds(3) == [1_700_000, 1_700_001, 1_700_002]
    assert scenarios.report_seeds(1, seed=5) == [1_700_005]
    # a named report scene is development now, and later draws skip it
    assert scenarios.split_of("random-1760019") == "development"
    assert scenarios.split_of("random-1760018") == "report"
    assert scenarios.report_seeds(3, seed=40_006) == [1_740_006, 1_740_008, 1_740_010]


@pytest.mark.parametrize("name", SUITES)
def test_every_suite_scene_is_a_development_scene(name):
    for entry in suite_entries(name):
        key = entry_key(entry)
        assert scenarios.split_of(key) == "development", key
        assert scenarios.is_development(key)


def test_the_shipped_policys_selection_env_is_development():
    from dcm_gym.training import shipped_policy_path

    record = yaml.safe_load((Path(shipped_policy_path()) / "config.yml").read_text())
    evaluation = record["experiment"]["eval_env_kwargs"]
    assert evaluation["scenario"] == "held_out"
    seeds = scenarios.held_out_seeds(evaluation["n_scenarios"], seed=evaluation["split_seed"])
    assert all(scenarios.split_of(f"random-{s}") == "development" for s in seeds), seeds


@pytest.mark.parametrize(
    ("name", "split"),
    [
        ("random-0", "training"),
        ("random-999999", "training"),
        ("ramp-3", "training"),
        ("random-1000000", "development"),
        ("random-1000049", "development"),
        ("random-1000050", "held_out"),
        ("random-1001019", "development"),
        ("random-1001020", "held_out"),
        ("stepping_stones-1001004", "development"),
        ("stepping_stones-1001005", "held_out"),
        ("ramp-1000004", "held_out"),
        ("ramp-1000100", "held_out"),  # a generator development seed, not a family one
        ("random-1699999", "held_out"),
        ("random-1700000", "report"),
        ("two_hands-1700003", "report"),
        ("toro_hemisphere", "shipped"),
        ("toro_hemisphere~1000000", "shipped"),
        ("moon_walk-3", "shipped"),
        ("random-", "shipped"),
    ],
)
def test_split_of_names(name, split):
    assert scenarios.split_of(name) == split


def test_split_of_scenarios_and_bad_input():
    assert scenarios.split_of(scenarios.generate(3)) == "training"
    assert scenarios.split_of(scenarios.family_scene("ramp", 1_700_000)) == "report"
    with pytest.raises(DcmGymError, match="scene"):
        scenarios.split_of(3)
    with pytest.raises(DcmGymError, match="count"):
        scenarios.report_seeds(0)
    with pytest.raises(DcmGymError, match="seed"):
        scenarios.report_seeds(2, seed=-1)
