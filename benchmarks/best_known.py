"""Best-known g(V) per suite scene: every placement method, long budgets, restarts (issue 19).

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/best_known.py [--suites easy standard hard]
     [--workers 2] [--restarts 3]
Writes ``dcm_gym/scenarios/data/best_known/<suite>.json`` (read by
``dcm_gym.scenarios.best_known``) and prints a markdown summary for benchmarks/RESULTS.md.

Per scene, all from the rest VRPs V_ini (36) and inside the box V_ini +- 0.3 m where the method
has one: Nelder-Mead 1,000 iterations; CMA-ES with 3,000 evaluations for each of
``--restarts`` seeds; margin descent from V_ini and from ``--restarts`` seeded random points
of the box, with 60 margin steps and 30 smoothed-count iterations per temperature; the shipped
policy and policy + margin descent, in that order, stopping at the first g = 0 (the optimum).
The lowest g is kept with its waypoints; an existing entry
is replaced only by a strictly lower g, so the file never gets worse. A g of 0 is proven (the
certificate, or the cost model's point-by-point count); a g above 0 is an upper bound on the
scene's optimum. For those scenes :func:`dcm_gym.planning.infeasibility.box_lower_bound`
looks for hull points infeasible at every V of the box ``V_ini +- 0.3 m`` (reach limits and
single wrench rows, exact over the box, and points never all within reach together, by
:func:`~dcm_gym.planning.infeasibility.joint_reach_proof`): ``"status": "infeasible_in_box"``
with the bound (``box_bound``: g >= ``lower_bound`` for every V of the box, a witness point,
the joint proofs' margins) when it proves one, else ``"unsolved"`` (neither an optimum nor a
proof).

``--bounds-only`` re-derives the statuses and bounds of the shipped files without running any
method (seconds per scene).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

DATA = Path(__file__).resolve().parents[1] / "dcm_gym" / "scenarios" / "data" / "best_known"


def _runs(restarts: int):
    runs = [("nelder_mead", {"max_iterations": 1000}, None)]
    runs += [("cmaes", {"max_evaluations": 3000, "seed": seed}, None) for seed in range(restarts)]
    long_descent = {"max_iterations": 60, "smooth_iterations": 30}
    runs += [("margin_descent", long_descent, None)]
    runs += [("margin_descent", long_descent, seed) for seed in range(restarts)]
    runs += [("policy", {}, None), ("policy+descent", {}, None)]
    return runs


def scene_job(job: tuple) -> dict:
    """Every run on one scene (module level: it runs in worker processes)."""
    from dcm_gym import planning
    from dcm_gym.scenarios.suites import suite

    suite_name, index, restarts = job
    scenario = suite(suite_name)[index]
    scene = planning.prepare(scenario)
    best = {"g": float(scene.start_cost), "V": scene.rest.tolist(), "method": "rest"}
    per_method: dict[str, float] = {"rest": float(scene.start_cost)}
    for method, options, seed in _runs(restarts):
        if best["g"] == 0.0:  # g = 0 is the optimum: nothing left to find
            break
        label = method if seed is None else f"{method}@random{seed}"
        if seed is not None:  # a seeded random start in the box
            rng = np.random.default_rng(seed)
            start = scene.rest + rng.uniform(-0.3, 0.3, scene.rest.shape)
            from dcm_gym.planning.descent import margin_descent

            found = margin_descent(
                scenario, scene.rest, start=start, cost_model=scene.cost_model, **options
            )
            g, V = float(found.cost), found.V
        else:
            placed = planning.place(scene, method, **options)
            g, V = float(placed.g), np.asarray(placed.V)
        per_method[label] = min(g, per_method.get(label, np.inf))
        if g < best["g"]:
            best = {"g": g, "V": V.tolist(), "method": label}
    best["certified"] = bool(
        best["g"] == 0.0
        and planning.certificate_for(scene.cost_model).certify(np.asarray(best["V"]))
    )
    best["methods"] = per_method
    return {"name": scenario.name, **best, **box_status(scene, best["g"])}


#: Half extent of the box of the infeasibility bounds (the margin methods' and policy's box).
BOX_REGION = 0.3


def box_status(scene, g: float) -> dict:
    """``status`` (solved / infeasible_in_box / unsolved) and, for g > 0, the box bound."""
    if g == 0.0:
        return {"status": "solved"}
    from dcm_gym.planning.infeasibility import box_lower_bound

    bound = box_lower_bound(scene.cost_model, scene.rest, BOX_REGION)
    record = {
        "region": bound.region,
        "lower_bound": bound.lower_bound,
        "proven_points": int(bound.proven.sum()),
        "by_reach": int(bound.by_reach.sum()),
        "witness": bound.witness,
        "joint_reach": {str(i): margin for i, margin in bound.joint.items()},
        "joint_reach_all": bound.joint_all,
    }
    status = "infeasible_in_box" if bound.infeasible else "unsolved"
    return {"status": status, "box_bound": record}


def bounds_job(job: tuple) -> dict:
    """The status and box bound of one shipped entry (module level: worker processes)."""
    from dcm_gym import planning
    from dcm_gym.scenarios.suites import suite

    suite_name, index, g = job
    return box_status(planning.prepare(suite(suite_name)[index]), g)


def refresh_bounds(name: str, workers: int) -> dict:
    """Statuses and box bounds of a shipped file re-derived in place; returns its scenes."""
    from dcm_gym.parallel import map_ordered
    from dcm_gym.scenarios.suites import suite

    path = DATA / f"{name}.json"
    scenes = json.loads(path.read_text())["scenes"]
    order = [s.name for s in suite(name)]
    if set(order) != set(scenes):
        raise SystemExit(f"{path}: its scenes are not the suite's; run without --bounds-only")
    jobs = [(name, k, scenes[scene]["g"]) for k, scene in enumerate(order)]
    for scene, status in zip(order, map_ordered(bounds_job, jobs, workers=workers), strict=True):
        scenes[scene].pop("box_bound", None)
        scenes[scene].update(status)
    _write(path, name, scenes)
    return scenes


def _write(path: Path, name: str, scenes: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps({"suite": name, "scenes": scenes}, indent=1) + "\n")
    tmp.replace(path)


def main() -> None:
    from dcm_gym.parallel import map_ordered
    from dcm_gym.scenarios.suites import suite

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suites", nargs="+", default=["easy", "standard", "hard"])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--restarts", type=int, default=3)
    parser.add_argument(
        "--bounds-only",
        action="store_true",
        help="re-derive the shipped files' statuses and box bounds, run no method",
    )
    args = parser.parse_args()
    if args.restarts < 0 or args.workers < 1:
        parser.error("--restarts must be >= 0 and --workers >= 1")
    for name in args.suites:
        suite(name)  # an unknown suite fails here, before any worker starts
    DATA.mkdir(parents=True, exist_ok=True)
    print("## Best-known g per suite scene (`benchmarks/best_known.py`)\n")
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}; {time.strftime('%Y-%m-%d')}; {args.workers} workers, "
        f"{args.restarts} restarts\n"
    )
    print(
        "| suite | scenes | mean best-known g | solved (g = 0) | certified | infeasible in the "
        "box (proven) | unsolved | wall s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    proofs: list[str] = []
    for name in args.suites:
        started = time.perf_counter()
        if args.bounds_only:
            proofs += _summary(name, refresh_bounds(name, args.workers), started)
            continue
        jobs = [(name, k, args.restarts) for k in range(len(suite(name)))]
        rows = list(map_ordered(scene_job, jobs, workers=args.workers))
        path = DATA / f"{name}.json"
        old = json.loads(path.read_text())["scenes"] if path.is_file() else {}
        scenes = {}
        for row in rows:
            entry = {k: v for k, v in row.items() if k != "name"}
            previous = old.get(row["name"])
            if previous is not None and previous["g"] <= entry["g"]:
                previous["methods"] = {
                    k: min(v, previous.get("methods", {}).get(k, np.inf))
                    for k, v in entry["methods"].items()
                }
                entry = previous
            scenes[row["name"]] = entry
        _write(path, name, scenes)
        proofs += _summary(name, scenes, started)
    if proofs:
        print("\nScenes proven infeasible in the box:\n")
        print("\n".join(proofs))


def _summary(name: str, scenes: dict, started: float) -> list[str]:
    """Print the suite's table row; return a line per scene proven infeasible in the box."""
    g = np.array([e["g"] for e in scenes.values()])
    certified = sum(bool(e["certified"]) for e in scenes.values())
    statuses = [e["status"] for e in scenes.values()]
    print(
        f"| `{name}` | {len(g)} | {g.mean():.3f} | {int((g == 0).sum())}/{len(g)} | "
        f"{certified}/{len(g)} | {statuses.count('infeasible_in_box')}/{len(g)} | "
        f"{statuses.count('unsolved')}/{len(g)} | {time.perf_counter() - started:.0f} |"
    )
    proofs = []
    for scene, entry in scenes.items():
        if entry["status"] == "infeasible_in_box":
            bound = entry["box_bound"]
            how = []
            if bound["proven_points"]:
                how.append(
                    f"{bound['proven_points']} hull points infeasible in the whole box, "
                    f"{bound['by_reach']} by reach"
                )
            if bound["joint_reach"]:
                margins = ", ".join(
                    f"{i} ({1e3 * m:.1f} mm)" for i, m in bound["joint_reach"].items()
                )
                how.append(f"the points of waypoint(s) {margins} never all within reach")
            if bound["joint_reach_all"] is not None:
                how.append(
                    "all waypoints' points never all within reach "
                    f"({1e3 * bound['joint_reach_all']:.1f} mm)"
                )
            proofs.append(
                f"- `{name}` `{scene}`: best-known g {entry['g']:.3f}; "
                f"g >= {bound['lower_bound']:.2g} at every V of V_ini +- {bound['region']} m: "
                + "; ".join(how)
            )
    return proofs


if __name__ == "__main__":
    main()
