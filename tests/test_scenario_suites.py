"""The shipped suites: fixed, held out, never trivially feasible, and hard where they say so."""

import numpy as np
import pytest

from dcm_gym.errors import DcmGymError
from dcm_gym.planning import cost, initial_waypoints, nelder_mead
from dcm_gym.scenarios import HELD_OUT_SEED_START, suite
from dcm_gym.scenarios.suites import SUITES, entry_key, suite_entries


@pytest.mark.parametrize("name", SUITES)
def test_suite_scenes_match_their_entries_and_are_held_out(name):
    entries = suite_entries(name)
    scenes = suite(name)
    assert len(scenes) == len(entries) >= 20
    assert len({entry_key(e) for e in entries}) == len(entries)  # no scene twice
    for entry, scene in zip(entries, scenes, strict=True):
        assert scene.name == entry_key(entry)
        assert scene.n_waypoints == entry["n"]
        seed = entry.get("generator", entry.get("seed"))
        assert seed >= HELD_OUT_SEED_START


@pytest.mark.parametrize("name", SUITES)
def test_no_suite_scene_starts_feasible(name):
    # g(V_ini) recomputed now, from the scene: a scene that starts at g = 0 measures nothing
    for entry, scene in zip(suite_entries(name), suite(name), strict=True):
        g = cost(initial_waypoints(scene), scene)
        assert g > 0.0, entry_key(entry)
        assert g == pytest.approx(entry["g_ini"], abs=0.05), entry_key(entry)


def test_suites_cover_every_family_and_the_files_say_hard_is_hard():
    # what the suite files record (the choice rules of benchmarks/make_suites.py)
    from dcm_gym.scenarios.families import FAMILIES

    standard = suite_entries("standard")
    assert {e["family"] for e in standard if "family" in e} == set(FAMILIES)
    assert any("generator" in e for e in standard)
    hard = suite_entries("hard")
    assert len(hard) >= 30
    assert all(e["g_nm"] > 0.0 for e in hard)
    assert np.mean([e["g_nm"] for e in hard]) >= 0.2
    assert all(e["g_nm"] == 0.0 for e in suite_entries("easy"))


@pytest.mark.parametrize(("name", "index"), [("hard", 3), ("hard", 15), ("hard", 27), ("easy", 1)])
def test_hard_is_hard_and_easy_is_easy_recomputed(name, index):
    # the paper's baseline re-run now on a few scenes (the slow test below runs more): the
    # recorded g_nm is what Nelder-Mead-200 from V_ini reaches, > 0 on hard, 0 on easy
    entry, scene = suite_entries(name)[index], suite(name)[index]
    result = nelder_mead(scene, None, 200)
    assert result.cost == pytest.approx(entry["g_nm"], abs=1e-3), entry_key(entry)
    assert (result.cost > 0.0) if name == "hard" else (result.cost == 0.0), entry_key(entry)


@pytest.mark.slow
def test_nelder_mead_still_leaves_hard_scenes_infeasible():
    # re-run the paper's baseline on a spread of hard scenes: the recorded g_nm must hold
    entries, scenes = suite_entries("hard"), suite("hard")
    for k in range(0, len(scenes), 6):
        result = nelder_mead(scenes[k], None, 200)
        assert result.cost > 0.0, entry_key(entries[k])
        assert result.cost == pytest.approx(entries[k]["g_nm"], abs=0.1), entry_key(entries[k])


def test_unknown_suite_names_the_argument():
    with pytest.raises(DcmGymError, match="name"):
        suite("medium")
    with pytest.raises(DcmGymError, match="name"):
        suite_entries(3)
