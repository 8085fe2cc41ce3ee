"""RL baselines over several seeds: spread of the suite results and flatness of the curves.

Issue 19 asks for PPO, SAC and BC + PPO "with budgets large enough that the validation curve
is flat over its last 30 %", reported as mean and spread over seeds 0-2. One baselines run
(:func:`dcm_gym.training.baselines.run_baselines`) trains one method with one seed and
writes ``results.json``; :func:`summarize_seeds` combines such results, method by method:

- per suite: the mean over seeds of each run's mean g (and their sample standard deviation,
  ``ddof=1``, 0 for one seed), the mean of the runs' median g, and the rollouts summed;
- per run: :func:`curve_drift` of its validation curve (the EvalCallback means, what "flat"
  is decided on) and of its training returns (exploring, on the training scenes).

:func:`curve_drift` is the flatness measure: the least-squares line through the validation
returns whose steps lie in the last ``window`` share of the run's steps, and the change of
that line across the window (its slope times the window's length in steps), with its
standard error. A run is flat when the drift is within :data:`FLAT_TOLERANCE` or within
:data:`NOISE_FACTOR` standard errors of 0: the validation means are noisy (a few scenes per
evaluation), and a trend smaller than their noise is not one the run shows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dcm_gym.errors import InvalidArgumentError

__all__ = ["FLAT_TOLERANCE", "NOISE_FACTOR", "TAIL", "curve_drift", "summarize_seeds"]

#: Share of the run's env steps over which the validation curve must be flat (the issue's).
TAIL = 0.3
#: Largest change of the validation return's line across the tail called flat (in g units:
#: the return is -g, g in [0, n]; 0.01 is a hundredth of one waypoint's hull).
FLAT_TOLERANCE = 0.01
#: ... or within this many standard errors of 0 (no trend the evaluations' noise can tell).
NOISE_FACTOR = 2.0


def curve_drift(
    steps: Sequence[float],
    returns: Sequence[float],
    window: float = TAIL,
    total: float | None = None,
) -> dict:
    """Change of the validation return across the last ``window`` of a run's steps.

    Args:
        steps: env steps of the evaluations (increasing).
        returns: mean validation return at each of them.
        window: share of the run's steps, in (0, 1].
        total: the run's env steps (the window ends there); default the last evaluation's.

    Returns:
        ``{"drift", "drift_error", "points", "start", "end", "last"}``: the fitted change
        across the window (positive: still improving) and its standard error (from the
        residuals, ``n - 2`` degrees of freedom), the number of evaluations in the window,
        its first and last step, and the mean of its returns (None when it holds none).
        ``drift`` is None with fewer than 3 evaluations in the window (too few to call a
        curve flat).

    Raises:
        InvalidArgumentError: a bad window, lengths that differ, or steps not increasing.
    """
    if not 0.0 < float(window) <= 1.0:
        raise InvalidArgumentError(f"window: must be in (0, 1], got {window}")
    x = np.asarray(steps, dtype=float)
    y = np.asarray(returns, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise InvalidArgumentError(
            f"steps, returns: expected two 1-D sequences of one length, got {x.shape}, {y.shape}"
        )
    if x.size and (np.any(np.diff(x) <= 0) or not np.all(np.isfinite(x))):
        raise InvalidArgumentError("steps: must be finite and increasing")
    if not np.all(np.isfinite(y)):
        raise InvalidArgumentError("returns: must be finite")
    if x.size == 0:
        return {
            "drift": None,
            "drift_error": None,
            "points": 0,
            "start": None,
            "end": None,
            "last": None,
        }
    end = float(x[-1]) if total is None else float(total)
    if end < float(x[-1]):
        raise InvalidArgumentError(f"total: {total} is before the last evaluation ({x[-1]})")
    start = end * (1.0 - float(window))
    tail = x >= start
    xs, ys = x[tail], y[tail]
    last = float(ys.mean()) if xs.size else None
    summary = {"points": int(xs.size), "start": start, "end": end, "last": last}
    if xs.size < 3:
        return {"drift": None, "drift_error": None, **summary}
    slope, intercept = np.polyfit(xs, ys, 1)
    residuals = ys - (slope * xs + intercept)
    spread = float(np.sum((xs - xs.mean()) ** 2))
    error = np.sqrt(float(residuals @ residuals) / (xs.size - 2) / spread) if spread else 0.0
    return {
        "drift": float(slope * (end - start)),
        "drift_error": float(error * (end - start)),
        **summary,
    }


def summarize_seeds(
    results: Sequence[Mapping[str, Any]], tolerance: float = FLAT_TOLERANCE
) -> dict[str, dict]:
    """Combine baselines runs (each ``results.json`` of one seed) method by method.

    Args:
        results: loaded ``results.json`` of :func:`~dcm_gym.training.baselines.run_baselines`
            runs; a run may hold several methods, every (method, seed) at most once.
        tolerance: largest ``|drift|`` called flat, whatever the noise (a run is flat when
            ``|drift| <= max(tolerance, NOISE_FACTOR * drift_error)``).

    Returns:
        method -> ``{"label", "seeds", "env_steps", "wall_seconds", "runs", "groups",
        "flat"}``: ``runs`` per seed (env steps, wall seconds, ``curve`` the
        :func:`curve_drift` of the validation curve and ``flat`` its verdict, ``train_curve``
        the same of the training returns), ``groups`` per suite (``n_seeds``, ``mean_g`` and
        ``std_g`` over the seeds' means, ``median_g`` the mean of their medians,
        ``rollout_successes`` / ``n_rollouts`` summed when rolled out), ``flat`` whether
        every run's validation curve is flat.

    Raises:
        InvalidArgumentError: no results, or one (method, seed) twice.
    """
    if not results:
        raise InvalidArgumentError("results: no baselines run to summarize")
    runs: dict[str, dict[int, Mapping[str, Any]]] = {}
    for result in results:
        seed = int(result["seed"])
        for method, info in result["methods"].items():
            if seed in runs.setdefault(method, {}):
                raise InvalidArgumentError(f"results: {method} seed {seed} appears twice")
            runs[method][seed] = info
    summary: dict[str, dict] = {}
    for method, by_seed in runs.items():
        seeds = sorted(by_seed)
        per_run = {}
        for seed in seeds:
            info = by_seed[seed]
            curve = info.get("curve") or {}
            drift = curve_drift(
                curve.get("eval_steps", []),
                curve.get("eval_return", []),
                total=float(info["env_steps"]),
            )
            flat = drift["drift"] is not None and abs(drift["drift"]) <= max(
                tolerance, NOISE_FACTOR * drift["drift_error"]
            )
            train = curve_drift(
                curve.get("train_steps", []),
                curve.get("train_return", []),
                total=float(info["env_steps"]),
            )
            per_run[seed] = {
                "env_steps": int(info["env_steps"]),
                "wall_seconds": float(info["wall_seconds"]),
                "curve": drift,
                "train_curve": train,
                "flat": bool(flat),
            }
        groups: dict[str, dict] = {}
        names = dict.fromkeys(g for s in seeds for g in (by_seed[s].get("groups") or {}))
        for group in names:
            stats = [by_seed[s]["groups"][group] for s in seeds if group in by_seed[s]["groups"]]
            means = np.array([float(st["mean_g"]) for st in stats])
            entry = {
                "n_seeds": len(stats),
                "mean_g": float(means.mean()),
                "std_g": float(means.std(ddof=1)) if means.size > 1 else 0.0,
                "median_g": float(np.mean([float(st["median_g"]) for st in stats])),
                "n": int(stats[0]["n"]),
            }
            if all("n_rollouts" in st for st in stats):
                entry["rollout_successes"] = int(sum(st["rollout_successes"] for st in stats))
                entry["n_rollouts"] = int(sum(st["n_rollouts"] for st in stats))
            groups[group] = entry
        summary[method] = {
            "label": by_seed[seeds[0]].get("label", method),
            "seeds": seeds,
            "env_steps": [per_run[s]["env_steps"] for s in seeds],
            "wall_seconds": [per_run[s]["wall_seconds"] for s in seeds],
            "runs": per_run,
            "groups": groups,
            "flat": all(per_run[s]["flat"] for s in seeds),
        }
    return summary
