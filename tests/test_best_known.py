"""Best-known g per suite scene: the shipped files, and the gaps the evaluation reports.

Truths: g(V) recomputed from the stored waypoints by the cost model, the corner-force LP of
tests/_references_lp for stored g = 0 entries, and hand arithmetic for the summary's gaps.
"""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.errors import ScenarioError
from tests._references_lp import cost_bounds


@pytest.mark.parametrize("suite", ["standard", "hard"])
def test_every_suite_scene_has_a_best_known_g(suite):
    known = scenarios.best_known(suite)
    names = [s.name for s in scenarios.suite(suite)]
    assert sorted(known) == sorted(names)
    assert all(g >= 0.0 and np.isfinite(g) for g in known.values())
    waypoints = scenarios.best_known_waypoints(suite)
    scenes = scenarios.suite(suite)
    for scene in scenes[:: max(1, len(scenes) // 4)]:  # a spread of scenes: the stored V gives g
        assert planning.cost(waypoints[scene.name], scene) == pytest.approx(known[scene.name])
    # the LP on the smallest scene stored at g = 0: no hull point clearly infeasible
    # (optimizers stop on the boundary, so points within the LP's undecided band may remain)
    scene = min((s for s in scenes if known[s.name] == 0.0), key=lambda s: s.n_waypoints)
    schedule = [int(k) for k in scene.waypoint_stances]
    assert cost_bounds(scene, waypoints[scene.name], schedule)[0] == 0.0


def test_best_known_refuses_unknown_suites():
    with pytest.raises(ScenarioError, match="suite"):
        scenarios.best_known("medium")


@pytest.mark.parametrize("suite", ["standard", "hard"])
def test_statuses_say_solved_proven_infeasible_in_the_box_or_unsolved(suite):
    entries = scenarios.best_known_entries(suite)
    statuses = {name: entry["status"] for name, entry in entries.items()}
    assert set(statuses.values()) <= {"solved", "infeasible_in_box", "unsolved"}
    for name, entry in entries.items():
        assert (entry["status"] == "solved") == (entry["g"] == 0.0), name
        if entry["g"] == 0.0:
            continue
        bound = entry["box_bound"]
        assert bound["region"] == 0.3
        assert (entry["status"] == "infeasible_in_box") == (bound["lower_bound"] > 0.0), name
        proofs = bound["witness"] is not None or bound["joint_reach"] or bound["joint_reach_all"]
        assert bool(proofs) == (bound["lower_bound"] > 0.0), name
    # the reach proofs of table_hand-1001002 (single points) and wall_hand-1001002 (waypoint
    # 8's points together); tests/test_infeasibility.py checks both bounds
    if suite == "hard":
        joint = entries["wall_hand-1001002"]["box_bound"]
        assert entries["wall_hand-1001002"]["status"] == "infeasible_in_box"
        assert joint["witness"] is None and float(joint["joint_reach"]["8"]) > 1e-3
        proven = entries["table_hand-1001002"]
        assert proven["status"] == "infeasible_in_box"
        assert proven["box_bound"]["witness"]["kind"] == "reach"
        assert 0.0 < proven["box_bound"]["lower_bound"] <= proven["g"]
