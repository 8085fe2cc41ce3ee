"""The shipped policy's own placement time per scene, with its nearest certified step (issue 19).

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_policy_placement.py
[--held-out 50] [--repeats 3]`` (prints a markdown section for ``benchmarks/RESULTS.md``).

Scenes: the first ``--held-out`` held-out generated walks and every ``standard`` and ``hard``
suite scene, prepared (rest VRPs, cost model, certificate) before anything is timed, so the
time is the placement's own: observe, act, certify, and then either the nearest certified
step (certified proposals) or one g(V) (rejected ones). Two line searches for the nearest
step are timed on the same proposals in the same run, scene by scene, round-robin over
``--repeats`` (median per scene): the shipped one (regula falsi on the worst certificate
margin, :func:`dcm_gym.training.policy._nearest_certified_step`) and the reference, the
12-halving bisection it replaced (``bisection`` below, written out here). Both keep a step
the certificate proves at g = 0.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import dcm_gym.training.policy as policy_module
from dcm_gym import scenarios
from dcm_gym.planning.certificate import FeasibilityCertificate
from dcm_gym.planning.scene import prepare


def bisection(certificate, rest, proposal, proposal_margin) -> float | None:
    """The reference: 12 halvings of [0, 1], one certificate check each (``s = 0`` first).

    Same contract as the shipped search: the caller has certified the proposal's groups
    unproven at the rest VRPs only, so the whole proposal is certified first (``None`` if
    it fails).
    """
    if not certificate.certify(proposal):
        return None
    if certificate.certify(rest):
        return 0.0
    low, high = 0.0, 1.0
    for _ in range(policy_module.NEAREST_HALVINGS):
        middle = 0.5 * (low + high)
        if certificate.certify(rest + middle * (proposal - rest)):
            high = middle
        else:
            low = middle
    return high


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--held-out", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    groups = {
        "held-out walks": [scenarios.generate(s) for s in scenarios.held_out_seeds(args.held_out)],
        "standard": scenarios.suite("standard"),
        "hard": scenarios.suite("hard"),
    }
    prepared = {name: [prepare(s) for s in scenes] for name, scenes in groups.items()}
    policy = policy_module.load_shipped_policy()
    calls = [0]
    margins = FeasibilityCertificate._margins  # every certificate evaluation goes through it

    def counted(self, Vs, groups):
        calls[0] += 1
        return margins(self, Vs, groups)

    FeasibilityCertificate._margins = counted
    searches = {"regula falsi (shipped)": policy_module._nearest_certified_step}
    searches["bisection (reference)"] = bisection
    for scenes in prepared.values():  # warm: certificates built, torch loaded
        for scene in scenes:
            policy.propose(scene)
    seconds = {(g, s): [] for g in prepared for s in searches}
    checks = {(g, s): 0 for g in prepared for s in searches}
    certified = {g: 0 for g in prepared}
    for group, scenes in prepared.items():
        for scene in scenes:
            per = {s: [] for s in searches}
            for _ in range(args.repeats):
                for label, search in searches.items():
                    policy_module._nearest_certified_step = search
                    calls[0] = 0
                    start = time.perf_counter()
                    result = policy.propose(scene)
                    per[label].append(time.perf_counter() - start)
                    if _ == 0:
                        checks[(group, label)] += calls[0]
            certified[group] += int(result.certified)
            for label in searches:
                seconds[(group, label)].append(float(np.median(per[label])))
    policy_module._nearest_certified_step = searches["regula falsi (shipped)"]

    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}, OPENBLAS_NUM_THREADS="
        f"{os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; median of {args.repeats} "
        "round-robin repeats per scene.\n"
    )
    print(
        "| scenes | certified proposals | line search | median ms | mean ms | certificate calls |"
    )
    print("|---|---|---|---|---|---|")
    for group, scenes in prepared.items():
        for label in searches:
            values = np.array(seconds[(group, label)]) * 1e3
            print(
                f"| {group} ({len(scenes)}) | {certified[group]} | {label} | "
                f"{np.median(values):.1f} | {values.mean():.1f} | {checks[(group, label)]} |"
            )
    everything = {
        label: np.concatenate([seconds[(g, label)] for g in prepared]) * 1e3 for label in searches
    }
    for label, values in everything.items():
        print(f"\nAll {values.size} scenes, {label}: median {np.median(values):.2f} ms.", end="")
    print(" Target: median <= 5 ms.")


if __name__ == "__main__":
    main()
