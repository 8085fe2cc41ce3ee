"""The exact g(V) = 0 certificate against one g(V) evaluation, and the policy's placement time.

Run: .venv/bin/python benchmarks/bench_certificate.py [--scenarios K]
Prints a markdown section for benchmarks/RESULTS.md ("## Certificate and learned placement").

Per scenario (toro_hemisphere and K held-out generated ones), at the margin-optimal placement
(every hull point feasible, so g(V) = 0 and the certificate must say so):

- one g(V) (38) with the default CostModel (every Algorithm-1 point through the fused
  polytope test), the reference;
- ``FeasibilityCertificate.certify`` (one bounded-simplex LP per polytope row, reach on the
  points), the same answer to "is g(V) = 0";
- the shipped policy's one-step placement (observation, network, certificate), and the
  200-iteration Nelder-Mead of the paper from V_ini, in the same run.
"""

from __future__ import annotations

import argparse
import os
import platform

import numpy as np

from dcm_gym import planning, scenarios
from dcm_gym.planning.certificate import certificate_for
from dcm_gym.planning.robust import robust_placement
from dcm_gym.planning.scene import prepared, scenario_key
from dcm_gym.training import load_shipped_policy

try:  # run as a script (benchmarks/ on sys.path) or imported as benchmarks.bench_certificate
    from bench_planning import median_time
except ImportError:  # pragma: no cover
    from benchmarks.bench_planning import median_time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=5)
    args = parser.parse_args()

    policy = load_shipped_policy()
    env = policy.make_env("toro_hemisphere")
    cases = [scenarios.load("toro_hemisphere")] + scenarios.held_out(args.scenarios)
    rows = []
    for scenario in cases:
        entry = prepared(scenario_key(scenario), lambda s=scenario: s)
        model = entry.cost_model
        certificate = certificate_for(model)
        V = robust_placement(scenario, entry.rest, max_evaluations=600, cost_model=model).V
        agree = certificate.certify(V) == (model.cost(V) == 0.0)
        t_g = median_time(lambda m=model, v=V: m.cost(v), 30)
        t_c = median_time(lambda c=certificate, v=V: c.certify(v), 30)
        policy.place(scenario, env=env)  # warm
        t_p = median_time(lambda s=scenario: policy.place(s, env=env), 10)
        nm = planning.nelder_mead(scenario, V0=entry.rest, max_iterations=200, cost_model=model)
        rows.append((scenario.name, int(model._n_points.sum()), t_g, t_c, agree, t_p, nm))

    cpu = platform.processor() or platform.machine()
    print("## Certificate and learned placement (`benchmarks/bench_certificate.py`)")
    print()
    print(
        f"Machine: {cpu}, {os.cpu_count()} cores (shared), Python {platform.python_version()}, "
        f"numpy {np.__version__}. Medians of 30 (g, certificate) and 10 (policy) runs at the "
        "margin-optimal V; Nelder-Mead once, from V_ini, stopping at g = 0."
    )
    print()
    print(
        "| scenario | hull points | one g(V) | certify | g / certify | same answer "
        "| policy placement | Nelder-Mead (evals) | NM / policy |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, points, t_g, t_c, agree, t_p, nm in rows:
        print(
            f"| {name} | {points} | {t_g * 1e3:.2f} ms | {t_c * 1e3:.2f} ms | {t_g / t_c:.1f}x "
            f"| {agree} | {t_p * 1e3:.2f} ms | {nm.seconds * 1e3:.0f} ms ({nm.evaluations}) "
            f"| {nm.seconds / t_p:.0f}x |"
        )


if __name__ == "__main__":
    main()
