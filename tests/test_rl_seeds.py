"""Seed summaries of the RL baselines: the curve's drift and the spread over seeds.

Truths: the textbook least-squares slope (sums of centred products, written out here), the
tail chosen by hand from the steps, and the statistics module's mean and sample deviation.
"""

import statistics

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.training.seeds import FLAT_TOLERANCE, curve_drift, summarize_seeds


def _slope(x, y):
    mx, my = sum(x) / len(x), sum(y) / len(y)
    num = sum((a - mx) * (b - my) for a, b in zip(x, y, strict=True))
    return num / sum((a - mx) ** 2 for a in x)


def test_a_straight_line_drifts_by_its_slope_times_the_window():
    steps = np.arange(1, 101) * 1000.0  # 1,000 ... 100,000
    returns = -0.5 + 2e-6 * steps
    drift = curve_drift(steps, returns, window=0.3)
    # the window is [70,000, 100,000]: 31 evaluations, a rise of 2e-6 * 30,000 = 0.06
    assert drift["points"] == 31
    assert drift["start"] == pytest.approx(70_000.0)
    assert drift["drift"] == pytest.approx(0.06, rel=1e-9)
    assert drift["last"] == pytest.approx(np.mean(returns[69:]))


def test_the_window_ends_at_the_run_not_at_the_last_evaluation():
    steps = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0]
    returns = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0]
    # total 100: the window [70, 100] holds the evaluations at 70 and 80 only
    assert curve_drift(steps, returns, total=100.0)["drift"] is None
    assert curve_drift(steps, returns, total=100.0)["points"] == 2
    with pytest.raises(InvalidArgumentError, match="total"):
        curve_drift(steps, returns, total=50.0)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-3.0, 0.0, allow_nan=False), min_size=3, max_size=40),
    st.floats(0.05, 1.0),
)
def test_the_drift_is_the_least_squares_line_over_the_tail(values, window):
    steps = [100.0 * (i + 1) for i in range(len(values))]
    end = steps[-1]
    tail = [i for i, s in enumerate(steps) if s >= end * (1 - window)]
    drift = curve_drift(steps, values, window=window)
    assert drift["points"] == len(tail)
    if len(tail) < 3:
        assert drift["drift"] is None
        return
    x, y = [steps[i] for i in tail], [values[i] for i in tail]
    expected = _slope(x, y) * (end - end * (1 - window))
    assert drift["drift"] == pytest.approx(expected, abs=1e-9)


def test_bad_curves_are_refused_with_the_argument_named():
    with pytest.raises(InvalidArgumentError, match="window"):
        curve_drift([1, 2, 3], [0, 0, 0], window=0.0)
    with pytest.raises(InvalidArgumentError, match="steps, returns"):
        curve_drift([1, 2, 3], [0, 0])
    with pytest.raises(InvalidArgumentError, match="steps"):
        curve_drift([1, 3, 2], [0, 0, 0])
    with pytest.raises(InvalidArgumentError, match="returns"):
        curve_drift([1, 2, 3], [0, float("nan"), 0])
    assert curve_drift([], [])["drift"] is None


def _run(seed, method, means, flat_curve=True):
    steps = list(np.linspace(1000, 10000, 10))
    rise = 0.0 if flat_curve else 0.2
    returns = [-0.1 + rise * s / 10000 for s in steps]
    groups = {
        name: {"mean_g": m, "median_g": m / 2, "n": 4, "rollout_successes": 1, "n_rollouts": 2}
        for name, m in means.items()
    }
    return {
        "seed": seed,
        "methods": {
            method: {
                "label": method.upper(),
                "env_steps": 10000,
                "wall_seconds": 60.0 * (seed + 1),
                "curve": {
                    "eval_steps": steps,
                    "eval_return": returns,
                    "train_steps": steps,
                    "train_return": returns,
                },
                "groups": groups,
            }
        },
    }


def test_the_spread_over_seeds_is_the_sample_deviation_of_the_runs_means():
    means = [0.9, 1.4, 1.1]
    results = [_run(s, "ppo", {"hard": m, "standard": m / 3}) for s, m in enumerate(means)]
    results.append(_run(0, "sac", {"hard": 2.0}, flat_curve=False))
    summary = summarize_seeds(results)
    hard = summary["ppo"]["groups"]["hard"]
    assert hard["n_seeds"] == 3
    assert hard["mean_g"] == pytest.approx(statistics.mean(means))
    assert hard["std_g"] == pytest.approx(statistics.stdev(means))
    assert hard["median_g"] == pytest.approx(statistics.mean(m / 2 for m in means))
    assert (hard["rollout_successes"], hard["n_rollouts"]) == (3, 6)
    assert summary["ppo"]["seeds"] == [0, 1, 2]
    assert summary["ppo"]["flat"] is True
    # the rising curve: 0.2 * (10,000 - 7,000) / 10,000 = 0.06 across the window
    sac = summary["sac"]
    assert sac["groups"]["hard"]["std_g"] == 0.0
    assert sac["runs"][0]["curve"]["drift"] == pytest.approx(0.06)
    assert sac["runs"][0]["curve"]["drift"] > FLAT_TOLERANCE
    assert sac["flat"] is False


def test_a_seed_twice_or_nothing_is_refused():
    with pytest.raises(InvalidArgumentError, match="twice"):
        summarize_seeds([_run(0, "ppo", {"hard": 1.0}), _run(0, "ppo", {"hard": 2.0})])
    with pytest.raises(InvalidArgumentError, match="results"):
        summarize_seeds([])


def test_the_drift_error_is_the_textbook_standard_error_of_the_slope():
    rng = np.random.default_rng(3)
    steps = np.arange(1, 41) * 500.0
    returns = -0.2 + 1e-6 * steps + rng.normal(0.0, 0.05, steps.size)
    drift = curve_drift(steps, returns, window=1.0)
    x, y = list(steps), list(returns)
    b = _slope(x, y)
    a = sum(y) / len(y) - b * sum(x) / len(x)
    mx = sum(x) / len(x)
    se = (sum((yi - a - b * xi) ** 2 for xi, yi in zip(x, y, strict=True)) / (len(x) - 2)) ** 0.5
    se /= sum((xi - mx) ** 2 for xi in x) ** 0.5
    assert drift["drift_error"] == pytest.approx(se * steps[-1], rel=1e-9)


def test_a_trend_inside_the_noise_is_flat_and_one_above_it_is_not():
    noisy = _run(0, "ppo", {"hard": 1.0})
    curve = noisy["methods"]["ppo"]["curve"]
    steps = np.linspace(250, 10000, 40)
    noise = np.random.default_rng(1).normal(0.0, 0.3, steps.size)
    # a rise of 0.05 across the window under noise of 0.3 per evaluation
    curve["eval_steps"] = list(steps)
    curve["eval_return"] = list(-0.5 + 0.05 * steps / 3000 + noise)
    rising = _run(1, "ppo", {"hard": 1.0}, flat_curve=False)  # 0.06, no noise
    summary = summarize_seeds([noisy, rising])
    run = summary["ppo"]["runs"][0]
    assert abs(run["curve"]["drift"]) > FLAT_TOLERANCE
    assert abs(run["curve"]["drift"]) <= 2.0 * run["curve"]["drift_error"]
    assert run["flat"] is True
    assert summary["ppo"]["runs"][1]["flat"] is False
    assert summary["ppo"]["flat"] is False
