"""How ``toro_paper``'s parameters were chosen: a grid over reach limits and friction (issue 19).

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/tune_toro_paper.py [--top 10]

``toro_paper`` is ``toro_hemisphere`` (the paper's Section VI geometry: feet c1, c2, c4, the
left hand c3 on its support, the hemisphere) with a tighter robot, so that Nelder-Mead-200
from the rest VRPs (36) behaves as in the paper: g(V_ini) about 0.50 and about 0.42 after 200
iterations, where it stalls. The grid varies the feet's and the hand's CoM-distance limits and
the friction coefficient of every contact; each point is scored by its distance to the
paper's pair (0.50, 0.42). The script prints the best points; the shipped file takes the best
one (the parameters are listed in its description).
"""

from __future__ import annotations

import argparse
import copy
import itertools
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

PAPER = (0.50, 0.42)


def scene(foot, hand, friction):
    from dcm_gym import scenarios
    from dcm_gym.scenarios.scenario import scenario_from_dict, scenario_to_dict

    data = copy.deepcopy(scenario_to_dict(scenarios.load("toro_hemisphere")))
    data["robot"]["reach"] = {"foot": list(foot), "hand": list(hand)}
    for contact in data["contacts"].values():
        contact["friction"] = friction
    data["name"] = f"toro_paper-grid-{foot}-{hand}-{friction}"
    return scenario_from_dict(data)


def score(foot, hand, friction):
    from dcm_gym import planning

    scenario = scene(foot, hand, friction)
    model = planning.CostModel(scenario)
    found = planning.nelder_mead(scenario, max_iterations=200, cost_model=model)
    return float(found.initial_cost), float(found.cost)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=10)
    args = parser.parse_args()
    feet = [(0.6, 1.04), (0.6, 1.0), (0.7, 1.0), (0.75, 0.98), (0.8, 0.98)]
    hands = [(0.15, 0.7), (0.15, 0.6), (0.3, 0.6), (0.4, 0.6)]
    frictions = [0.7, 0.5, 0.4]
    rows = []
    for foot, hand, friction in itertools.product(feet, hands, frictions):
        try:
            g0, g = score(foot, hand, friction)
        except Exception as error:  # noqa: BLE001 - a grid point without rest VRPs is skipped
            print(f"skip {foot} {hand} {friction}: {error}")
            continue
        rows.append((abs(g0 - PAPER[0]) + abs(g - PAPER[1]), foot, hand, friction, g0, g))
    rows.sort()
    print("| foot reach (m) | hand reach (m) | friction | g(V_ini) | g after NM-200 |")
    print("|---|---|---|---|---|")
    for _, foot, hand, friction, g0, g in rows[: args.top]:
        print(f"| {foot} | {hand} | {friction} | {g0:.3f} | {g:.3f} |")


if __name__ == "__main__":
    main()
