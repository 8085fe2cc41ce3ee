"""Scene preparation per cold scene: rest VRPs (36) plus the cost model (38), new vs previous.

Run: OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_scene_prep.py [--scenes 20]
[--rounds 3]
Prints a markdown section for benchmarks/RESULTS.md ("## Scene preparation").

"Cold" means nothing about the scene is cached: each scene is a fresh object (no per-scenario
rest VRPs, feasibility checker or cost model) and the disk cache is off; process-wide caches
that do not depend on the scene (Algorithm 1's coefficient vertices for a given n and duration
bounds, imports) are warmed once before timing, for both implementations.

- new: ``dcm_gym.envs.sources.prepared`` without the disk cache: rest VRPs (36) by Newton
  steps on the strictly convex distribution (34'), each step QP solved by the checked
  active-set method of ``dcm_gym.planning.rest_qp`` (piqp where its check does not settle),
  the wrench polytopes (one cross-section hull each, Qhull's merged facets read directly,
  generators from the per-shape cache), the cost model and g(V_ini);
- previous (reference, kept below as it was at commit aa812ac~1): rest VRPs by Nelder-Mead over
  the objective of (36) with the distribution of QP (34) (cone generators rebuilt with
  ``np.cross`` for every query), polytopes by the hull of the origin and the generators in
  6-D; the same cost model code is then built on those polytopes and evaluated at V_ini;
- disk hit: ``prepared`` with the per-user disk cache warm (a new process's first reset).

Times are CPU seconds of this process (``time.process_time``): the 2-core machine is shared
with other jobs, which inflates wall-clock times unevenly; the ratio is from one run. A last
pass over the same generated scenes (fresh objects) splits the new preparation into its parts
with timers around the functions that compute them (rest VRPs, wrench polytopes and their
Qhull calls, g(V_ini)); it does not enter the ratios.
"""

from __future__ import annotations

import argparse
import copy
import os
import platform
import tempfile
import time

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError

os.environ["DCM_GYM_DISK_CACHE"] = "0"

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.contacts import polytope as polytope_module  # noqa: E402
from dcm_gym.contacts.feasibility import WrenchFeasibility  # noqa: E402
from dcm_gym.envs import sources  # noqa: E402
from dcm_gym.planning import rest as rest_module  # noqa: E402
from dcm_gym.planning import scene_cache  # noqa: E402

try:  # run as a script (benchmarks/ on sys.path) or imported as benchmarks.<module>
    from _cli import scratch_dir  # noqa: E402
except ImportError:  # pragma: no cover
    from benchmarks._cli import scratch_dir  # noqa: E402

# --------------------------------------------------------------------------- previous code
# Kept verbatim in substance from commit aa812ac~1 (dcm_gym/contacts/cones.py, qp.py,
# polytope.py, feasibility.py, planning/rest.py): only what the preparation used.


def old_pyramid(mu):
    return np.array([[mu, mu, 1.0], [-mu, mu, 1.0], [-mu, -mu, 1.0], [mu, -mu, 1.0]])


def old_contact_generators(contact):
    edges = old_pyramid(float(contact.friction))
    corners = contact.local_corners
    forces = np.tile(edges, (corners.shape[0], 1))
    arms = np.repeat(corners, edges.shape[0], axis=0)
    torques = np.cross(arms, forces)
    return np.vstack([forces.T, torques.T])


def old_stance_generators(stance):
    forces, torques, owner = [], [], []
    for k, contact in enumerate(stance):
        gen = old_contact_generators(contact)
        rot = contact.rotation
        f = rot @ gen[:3]
        t = rot @ gen[3:] + np.cross(contact.position, f.T).T
        forces.append(f)
        torques.append(t)
        owner.append(np.full(gen.shape[1], k))
    return np.hstack(forces), np.hstack(torques), np.concatenate(owner)


class OldStanceQP:
    def __init__(self, stance, weight, torque_scale=1.0, regularization=1e-9, eps=1e-9):
        import piqp

        self.piqp = piqp
        self.weight = float(weight)
        forces, torques, owner = old_stance_generators(stance)
        self._forces, self._torques, self.owner = forces, torques, owner
        self.n = forces.shape[1]
        self.regularization = regularization
        self._row_scale = np.array([1.0, 1.0, 1.0] + [1.0 / torque_scale] * 3)
        fmax = np.array([c.max_normal_force for c in stance])
        finite = np.flatnonzero(np.isfinite(fmax))
        solver = piqp.DenseSolver()
        solver.settings.verbose = False
        solver.settings.eps_abs = eps
        solver.settings.eps_rel = eps
        solver.settings.max_iter = 250
        p0 = np.asfortranarray(np.eye(self.n))
        kwargs = {"x_l": np.zeros(self.n), "x_u": np.full(self.n, np.inf)}
        if finite.size:
            g = np.zeros((finite.size, self.n))
            for row, k in enumerate(finite):
                g[row, owner == k] = 1.0
            kwargs.update(G=np.asfortranarray(g), h_u=fmax[finite] / self.weight)
        solver.setup(p0, np.zeros(self.n), **kwargs)
        self._solver = solver

    def solve(self, x, wrench):
        torques = self._torques - np.cross(x, self._forces.T).T
        m = np.vstack([self._forces, torques]) * self._row_scale[:, None]
        target = wrench * self._row_scale / self.weight
        p = m.T @ m
        p[np.diag_indices_from(p)] += self.regularization
        self._solver.update(P=np.asfortranarray(p), c=-(m.T @ target))
        self._solver.solve()
        lam = np.maximum(np.asarray(self._solver.result.x, dtype=float), 0.0)
        achieved = m @ lam
        residual = (achieved - target) / self._row_scale * self.weight
        return lam * self.weight, residual


def old_distribute(qp, x, stance, wrench):
    coefficients, residual = qp.solve(np.asarray(x, dtype=float), wrench)
    wrenches = np.zeros((len(stance), 6))
    start = 0
    for k, contact in enumerate(stance):
        gen = old_contact_generators(contact)
        count = gen.shape[1]
        wrenches[k] = gen @ coefficients[start : start + count]
        start += count
    return wrenches, residual


def old_rest_objective(x, stance, qp, robot, w):
    weight = robot.weight
    scale_t = weight * w.torque_length
    wrenches, residual = old_distribute(qp, x, stance, robot.weight_wrench)
    value = w.residual * (
        float(residual[:3] @ residual[:3]) / weight**2
        + float(residual[3:] @ residual[3:]) / scale_t**2
    )
    value += w.tangential * float(np.sum(wrenches[:, :2] ** 2)) / weight**2
    value += w.normal * float(np.sum(wrenches[:, 2] ** 2)) / weight**2
    value += w.torque * float(np.sum(wrenches[:, 3:] ** 2)) / scale_t**2
    z_ref = rest_module._reference_height(stance, robot.delta_z)
    value += w.height * ((x[2] - z_ref) / w.height_length) ** 2
    excess = 0.0
    for contact in stance.contacts:
        low, high = robot.reach[contact.kind]
        d = float(np.linalg.norm(x - contact.position))
        excess += max(0.0, low + w.reach_margin - d) ** 2
        excess += max(0.0, d - high + w.reach_margin) ** 2
    return value + w.reach * excess / w.height_length**2


def old_rest_vrps(scenario):
    robot = scenario.robot
    w = rest_module.RestWeights(normal=1e-3)  # the defaults of the previous implementation
    out = np.zeros((len(scenario.stances), 3))
    for k, stance in enumerate(scenario.stances):
        qp = OldStanceQP(stance, robot.weight)
        x0 = rest_module._start_point(stance, robot.delta_z)
        res = minimize(
            old_rest_objective,
            x0,
            args=(stance, qp, robot, w),
            method="Nelder-Mead",
            options={
                "initial_simplex": np.vstack([x0, x0 + 0.05 * np.eye(3)]),
                "xatol": 1e-4,
                "fatol": 1e-7,
                "maxfev": 600,
            },
        )
        out[k] = res.x
        OldStanceQP(stance, robot.weight).solve(res.x, robot.weight_wrench)  # feasible flag
    return out


def old_cone_halfspaces(gens):
    norms = np.linalg.norm(gens, axis=1)
    gens = gens[norms > 1e-12 * norms.max()] / norms[norms > 1e-12 * norms.max(), None]
    basis, complement = polytope_module._span(gens)
    rank = basis.shape[1]
    proj = gens @ basis
    try:
        hull = ConvexHull(np.vstack([np.zeros(rank), proj]))
    except QhullError:
        hull = ConvexHull(np.vstack([np.zeros(rank), proj]), qhull_options="QJ")
    eq = hull.equations
    normals = eq[np.abs(eq[:, -1]) <= 1e-9, :-1]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return polytope_module._unique_rows(normals) @ basis.T, complement


def old_polytope(stance, weight, torque_scale=1.0):
    """The previous WrenchPolytope for stances without bounded contacts (all shipped/generated)."""
    reference = stance.positions.mean(axis=0)
    forces, torques, _ = old_stance_generators(stance)
    torques = (torques - np.cross(reference, forces.T).T) / torque_scale
    ineq, eq = old_cone_halfspaces(np.vstack([forces, torques]).T)
    a, e = polytope_module._slice(ineq, np.zeros(0)), polytope_module._slice(eq, np.zeros(0))
    return polytope_module.WrenchPolytope.from_arrays(
        stance, weight, torque_scale, reference, a[0], a[1], e[0], e[1]
    )


def old_prepare(scenario):
    """Previous rest VRPs and polytopes; the cost model code of today on top of them."""
    vrps = old_rest_vrps(scenario)
    checker = WrenchFeasibility(scenario.robot)
    for stance in scenario.stances:
        if np.all(~np.isfinite([c.max_normal_force for c in stance])):
            checker.set_polytope(stance, old_polytope(stance, scenario.robot.weight))
    model = planning.CostModel(scenario, feasibility=checker)
    V = vrps[np.asarray(scenario.waypoint_stances)]
    return vrps, model.evaluate(V).cost


# --------------------------------------------------------------------------- timing


def cpu(fn):
    start = time.process_time()
    out = fn()
    return time.process_time() - start, out


_COMMIT_SNIPPET = """
import functools, os, statistics, sys, time
os.environ["DCM_GYM_DISK_CACHE"] = "0"
from dcm_gym import scenarios
from dcm_gym.envs import sources
sources.prepared("warm", functools.partial(scenarios.generate, 4999))  # imports, per-n caches
times = []
for seed in range(5000, 5000 + int(sys.argv[1])):
    scene = scenarios.generate(seed)
    start = time.process_time()
    sources.prepared("s%d" % seed, lambda scene=scene: scene)
    times.append(time.process_time() - start)
print(statistics.median(times))
"""


def time_commit(commit: str | None, scenes: int, rounds: int = 1) -> list[tuple[float, float]]:
    """Median CPU s of ``sources.prepared`` per cold generated scene, at a commit and now.

    The commit runs from a temporary ``git worktree`` in a subprocess, this working tree in
    another (same interpreter, same scenes), so the issue's "today" is measured in the same
    run as HEAD, not quoted. ``rounds`` pairs are run alternately (commit, now, commit, now,
    ...) so that a change of the machine's load during the run hits both sides alike.

    Returns:
        ``[(then, now), ...]``, one pair per round (``then`` is None without a commit).
    """
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")

    def run(path) -> float:
        out = subprocess.run(
            [sys.executable, "-c", _COMMIT_SNIPPET, str(scenes)],
            capture_output=True,
            text=True,
            env=dict(env, PYTHONPATH=str(path)),
            cwd=tempfile.gettempdir(),
            check=True,
        )
        return float(out.stdout.split()[-1])

    if commit is None:
        return [(None, run(root)) for _ in range(rounds)]
    tree = tempfile.mkdtemp(prefix="dcm-gym-commit-")
    subprocess.run(
        ["git", "-C", str(root), "worktree", "add", "--detach", "-f", tree, commit],
        capture_output=True,
        check=True,
    )
    try:
        return [(run(tree), run(root)) for _ in range(rounds)]
    finally:
        subprocess.run(
            ["git", "-C", str(root), "worktree", "remove", "--force", tree], capture_output=True
        )


def breakdown(datas, fresh) -> dict[str, float]:
    """Median CPU ms per generated scene of each part of ``prepared`` (timers around them)."""
    totals: dict[str, float] = {}
    patched = [
        (rest_module, "solve_rest_vrps", "rest VRPs (36)"),
        (polytope_module, "_facet_equations", "Qhull"),
    ]
    originals = [(obj, name, getattr(obj, name)) for obj, name, _ in patched]
    polytope_class = polytope_module.WrenchPolytope
    originals.append((polytope_class, "__init__", polytope_class.__init__))
    originals.append((planning.CostModel, "evaluate", planning.CostModel.evaluate))

    def timed(function, key):
        def wrapper(*args, **kwargs):
            start = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                totals[key] = totals.get(key, 0.0) + time.process_time() - start

        return wrapper

    for obj, name, key in patched:
        setattr(obj, name, timed(getattr(obj, name), key))
    polytope_module.WrenchPolytope.__init__ = timed(
        polytope_module.WrenchPolytope.__init__, "wrench polytopes"
    )
    planning.CostModel.evaluate = timed(planning.CostModel.evaluate, "g(V_ini)")
    rows = []
    try:
        for label, data in datas:
            if not label.startswith("generated"):
                continue
            totals.clear()
            scene = fresh(data)
            t_all, _ = cpu(lambda sc=scene, k=f"parts:{label}": sources.prepared(k, lambda: sc))
            rows.append(dict(totals, total=t_all))
            sources.clear_cache()
    finally:
        for obj, name, function in originals:
            setattr(obj, name, function)
    keys = ["total", "rest VRPs (36)", "wrench polytopes", "Qhull", "g(V_ini)"]
    out = {key: 1e3 * float(np.median([r.get(key, 0.0) for r in rows])) for key in keys}
    rest = [r["total"] - sum(r.get(k, 0.0) for k in keys[1:3] + keys[4:]) for r in rows]
    out["the rest (cost model, prepared)"] = 1e3 * float(np.median(rest))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument(
        "--issue-commit",
        default="5dd2b86",
        help="also time the commit the issue measured, from a git worktree ('' skips it)",
    )
    parser.add_argument(
        "--rounds", type=int, default=3, help="alternating runs of the commit and of now"
    )
    args = parser.parse_args()

    shipped = [n for n in scenarios.names() if not n.startswith("random-")]
    seeds = scenarios.training_seeds(args.scenes, 5000)
    datas = [
        (f"generated {s}", scenarios.scenario_to_dict(scenarios.generate(int(s)))) for s in seeds
    ]
    datas += [(name, scenarios.scenario_to_dict(scenarios.load(name))) for name in shipped]

    def fresh(data, shift=0.0):
        data = copy.deepcopy(data)
        for contact in data["contacts"].values():
            contact["position"][0] += shift
        return scenarios.scenario_from_dict(data)

    rows = []
    for label, data in datas:
        # warm what does not depend on the contacts (Algorithm 1's vertices and point counts
        # for this n and these duration bounds, imports): the same scene moved by 7.3 m
        sources.prepared(f"warm:{label}", lambda data=data: fresh(data, 7.3))
        old_prepare(fresh(data, 7.3))
        new_scene, old_scene = fresh(data), fresh(data)
        key = f"bench:{label}"
        wall = time.perf_counter()
        t_new, entry = cpu(lambda k=key, sc=new_scene: sources.prepared(k, lambda: sc))
        wall_new = time.perf_counter() - wall
        wall = time.perf_counter()
        t_old, (old_vrps, old_g) = cpu(lambda sc=old_scene: old_prepare(sc))
        wall_old = time.perf_counter() - wall
        new_vrps = planning.rest_vrps(entry.scenario)
        shift = float(np.max(np.linalg.norm(new_vrps - old_vrps, axis=1)))
        rows.append((label, t_new, t_old, entry.start_cost, old_g, shift, wall_new, wall_old))
        sources.clear_cache()

    parts = breakdown(datas, fresh)

    # disk hits: a new process's first reset of each scene
    folder = scratch_dir("scene-prep-")
    os.environ[scene_cache.ENV_DIR] = folder
    os.environ[scene_cache.ENV_SWITCH] = "1"
    for seed in seeds:
        sources.prepared(f"disk:{seed}", lambda s=seed: scenarios.generate(int(s)))
    sources.clear_cache()
    hits = []
    for seed in seeds:
        build = lambda s=seed: scenarios.generate(int(s))  # noqa: E731
        hits.append(cpu(lambda s=seed, build=build: sources.prepared(f"disk2:{s}", build))[0])
    sources.clear_cache()

    gen = [r for r in rows if r[0].startswith("generated")]
    ship = [r for r in rows if not r[0].startswith("generated")]
    med = lambda rs, i: float(np.median([r[i] for r in rs]))  # noqa: E731
    print("## Scene preparation (`benchmarks/bench_scene_prep.py`)\n")
    print(
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores shared "
        f"with other jobs, Python {platform.python_version()}, numpy {np.__version__}; CPU "
        "seconds of the process (`time.process_time`), one run, the ratio from that run. "
        "Preparation = rest VRPs (36) + wrench polytopes + cost model (38) + g(V_ini), each "
        "scene a fresh object with the disk cache off; the previous implementation "
        "(kept in the script) builds the same cost model on its own rest VRPs and polytopes.\n"
    )
    print(
        "| scenes | new, median (max) | previous, median (max) | ratio (median) | "
        "wall-clock ratio (median) | disk hit |"
    )
    print("|---|---|---|---|---|---|")
    groups = ((f"{len(gen)} generated training scenes", gen), (f"{len(ship)} shipped scenes", ship))
    for title, rs in groups:
        ratio = float(np.median([r[2] / r[1] for r in rs]))
        wall_ratio = float(np.median([r[7] / r[6] for r in rs]))
        hit = f"{1e3 * float(np.median(hits)):.1f} ms" if rs is gen else "-"
        print(
            f"| {title} | {1e3 * med(rs, 1):.1f} ms ({1e3 * max(r[1] for r in rs):.1f}) | "
            f"{1e3 * med(rs, 2):.0f} ms ({1e3 * max(r[2] for r in rs):.0f}) | **{ratio:.0f}x** | "
            f"{wall_ratio:.0f}x | {hit} |"
        )
    if args.issue_commit:
        pairs = time_commit(args.issue_commit, args.scenes, args.rounds)
        then = float(np.median([a for a, _ in pairs]))
        now = float(np.median([b for _, b in pairs]))
        each = ", ".join(f"{a / b:.1f}x" for a, b in pairs)
        print(
            f"\nAgainst the commit the issue measured ({args.issue_commit}, from a git worktree, "
            f"same {args.scenes} generated scenes, same run, subprocesses, {len(pairs)} "
            f"alternating rounds): {1e3 * then:.0f} ms then, {1e3 * now:.1f} ms now per cold "
            f"scene (median CPU, median of the rounds): **{then / now:.1f}x** (rounds: {each})."
        )
    print()
    print(
        "Where the new preparation's time goes (median CPU ms per generated scene, a separate "
        "pass with timers): "
        + ", ".join(f"{key} {value:.2f}" for key, value in parts.items())
        + " (Qhull is part of the wrench polytopes)."
    )
    print()
    print(
        "| scene | new (ms) | previous (ms) | g(V_ini) new | g(V_ini) previous | VRP shift (mm) |"
    )
    print("|---|---|---|---|---|---|")
    for label, t_new, t_old, g_new, g_old, shift, _, _ in ship + gen[:5]:
        print(
            f"| {label} | {1e3 * t_new:.1f} | {1e3 * t_old:.0f} | {g_new:.4f} | {g_old:.4f} | "
            f"{1e3 * shift:.1f} |"
        )


if __name__ == "__main__":
    main()
