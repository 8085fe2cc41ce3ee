"""Choose the shipped benchmark suites once: dcm_gym/scenarios/data/suites/<name>.yaml.

Run: OPENBLAS_NUM_THREADS=1 python benchmarks/make_suites.py [--workers 2] [--suite hard]

Each candidate scene gets g(V_ini) and Nelder-Mead-200 from V_ini (the paper's baseline,
``dcm_gym.planning.nelder_mead``); the rules that pick a suite's scenes from the candidates
are in ``RULES`` below and in the suite files' headers. Candidates are drawn in a fixed order,
so re-running the script reproduces the files (up to changes in the library itself, which is
why the files are shipped and not regenerated).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time
from pathlib import Path

import yaml

from dcm_gym.scenarios import HELD_OUT_SEED_START
from dcm_gym.scenarios.families import FAMILIES
from dcm_gym.scenarios.suites import entry_key, entry_scene

OUT = Path(__file__).resolve().parents[1] / "dcm_gym" / "scenarios" / "data" / "suites"
EASY_OFFSET = 100  # held-out generator seeds from HELD_OUT_SEED_START + 100 (evaluate uses 0-49)
STANDARD_OFFSET = 0
HARD_OFFSET = 1000

RULES = {
    "easy": "held-out generator scenes with g(V_ini) > 0 that Nelder-Mead-200 solves (g_nm = 0)",
    "standard": (
        "the first 4 held-out seeds of every scene family and the first 8 held-out generator "
        "seeds with g(V_ini) > 0"
    ),
    "hard": "held-out family scenes with g(V_ini) > 0 where Nelder-Mead-200 leaves g_nm > 0",
}
PER_FAMILY = 4
STANDARD_GENERATOR = 8
SIZES = {"easy": 24, "standard": PER_FAMILY * len(FAMILIES) + STANDARD_GENERATOR, "hard": 32}


def _measure(entry: dict) -> dict:
    from threadpoolctl import threadpool_limits

    from dcm_gym.planning import cost, initial_waypoints, nelder_mead

    with threadpool_limits(1):
        scene = entry_scene(entry)
        V0 = initial_waypoints(scene)
        g_ini = float(cost(V0, scene))
        row = dict(entry, n=int(V0.shape[0]), g_ini=round(g_ini, 4))
        if g_ini == 0.0:
            return dict(row, g_nm=0.0, seconds=0.0)
        start = time.perf_counter()
        result = nelder_mead(scene, V0, 200)
        return dict(row, g_nm=round(float(result.cost), 4), seconds=time.perf_counter() - start)


def _candidates(name: str):
    if name == "easy":
        for k in range(10_000):
            yield {"generator": HELD_OUT_SEED_START + EASY_OFFSET + k}
    offset = STANDARD_OFFSET if name == "standard" else HARD_OFFSET
    for k in range(10_000):
        if name == "standard":
            yield {"generator": HELD_OUT_SEED_START + EASY_OFFSET + 5000 + k}
        for family in FAMILIES:
            yield {"family": family, "seed": HELD_OUT_SEED_START + offset + k}


def _accept(name: str, row: dict, chosen: list[dict]) -> bool:
    if row["g_ini"] <= 0.0:
        return False
    if name == "easy":
        return row["g_nm"] == 0.0
    if name == "standard":
        if "generator" in row:
            return sum("generator" in r for r in chosen) < STANDARD_GENERATOR
        return sum(r.get("family") == row["family"] for r in chosen) < PER_FAMILY
    return row["g_nm"] > 0.0


def choose(name: str, workers: int, families=None, limit: int = 400) -> list[dict]:
    """Measure candidates in order until the suite is full; returns the chosen rows."""
    chosen: list[dict] = []
    seen = 0
    candidates = (c for c in _candidates(name) if not families or c.get("family", "") in families)
    with mp.get_context("spawn").Pool(workers) as pool:
        while len(chosen) < SIZES[name] and seen < limit:
            batch = [next(candidates) for _ in range(2 * workers)]
            seen += len(batch)
            for row in pool.map(_measure, batch):
                print(
                    f"{entry_key(row):28s} n={row['n']:2d} g_ini={row['g_ini']:.3f} "
                    f"g_nm={row['g_nm']:.3f} {row['seconds']:.1f}s",
                    flush=True,
                )
                if len(chosen) < SIZES[name] and _accept(name, row, chosen):
                    chosen.append(row)
    return chosen


def write(name: str, rows: list[dict]) -> Path:
    OUT.mkdir(parents=True, exist_ok=True)
    keep = ("generator", "family", "seed", "n", "g_ini", "g_nm")
    scenes = [{k: r[k] for k in keep if k in r} for r in rows]
    mean_nm = sum(r["g_nm"] for r in rows) / max(len(rows), 1)
    header = (
        f"# Suite {name!r}: {RULES[name]}.\n"
        f"# Chosen once by benchmarks/make_suites.py; {len(rows)} scenes, "
        f"mean g_ini {sum(r['g_ini'] for r in rows) / max(len(rows), 1):.3f}, "
        f"mean g_nm {mean_nm:.3f} (Nelder-Mead, 200 iterations, from V_ini).\n"
    )
    path = OUT / f"{name}.yaml"
    path.write_text(header + yaml.safe_dump({"name": name, "scenes": scenes}, sort_keys=False))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--suite", choices=sorted(SIZES), action="append")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--families", nargs="*", help="restrict the candidates (hard suite)")
    parser.add_argument("--limit", type=int, default=400, help="most candidates measured")
    args = parser.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    for name in args.suite or ["easy", "standard", "hard"]:
        rows = choose(name, args.workers, args.families, args.limit)
        print(f"{name}: {len(rows)} scenes -> {write(name, rows)}", flush=True)


if __name__ == "__main__":
    main()
