"""The duration planner answers in bounded time: time and evaluation budgets (issue 20, item 5).

The reproducer (``tests/data/table_two_hands.yaml``, both hands on a table) is a scene where
Nelder-Mead reaches g = 0 but no durations keep the torso clear of the table; the search used to
run for more than 15 minutes. Budgets are counted here independently of the planner: wall time
with ``time.perf_counter`` around the call, evaluations by counting the checker's batch calls.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.errors import BudgetExhaustedError, InfeasibleError, OutOfRangeError
from dcm_gym.sim import plan_for_rollout, plan_verdict
from dcm_gym.timing import TimingSettings, plan_durations

REPRO = Path(__file__).parent / "data" / "table_two_hands.yaml"


@pytest.fixture(scope="module")
def repro():
    scene = scenarios.load(REPRO)
    V = planning.place(scene, "nelder_mead", max_iterations=200).V
    return scene, V


class CountingFeasibility(WrenchFeasibility):
    """Counts the batch checks (the planner makes one per stance per evaluation)."""

    def __init__(self, robot) -> None:
        super().__init__(robot)
        self.batches = 0

    def feasible_batch(self, X, stance, W, backend=None):
        self.batches += 1
        return super().feasible_batch(X, stance, W, backend=backend)


def test_settings_validate_the_budget():
    with pytest.raises(OutOfRangeError, match="time_budget"):
        TimingSettings(time_budget=0.0)
    with pytest.raises(OutOfRangeError, match="max_evaluations"):
        TimingSettings(max_evaluations=0)
    assert TimingSettings().time_budget == 30.0
    assert TimingSettings(time_budget=None).time_budget is None


def test_evaluation_budget_stops_the_search_and_says_so(repro):
    scene, V = repro
    checker = CountingFeasibility(scene.robot)
    # the unbounded search needs many evaluations on this scene (infeasible with the torso
    # check, and many even without it): with the stance count per evaluation known, the
    # number of batch checks bounds the evaluations made
    stances_per_evaluation = None
    probe = CountingFeasibility(scene.robot)
    from dcm_gym.timing.evaluate import evaluate_durations

    evaluate_durations(V, scene, np.full(scene.n_waypoints - 1, 0.8), feasibility=probe)
    stances_per_evaluation = probe.batches
    assert stances_per_evaluation > 0
    with pytest.raises(BudgetExhaustedError, match="ran out of its budget") as info:
        plan_durations(V, scene, feasibility=checker, max_evaluations=7, restart_durations=())
    assert isinstance(info.value, InfeasibleError)
    assert checker.batches <= 7 * stances_per_evaluation
    assert "7 evaluations" in str(info.value)
    assert info.value.report["budget_exhausted"] is True


def test_time_budget_holds_for_one_search(repro):
    scene, V = repro
    options = dict(t_max=10.0, min_swing_time=5.0)  # a long search before it finds durations
    start = time.perf_counter()
    plan_durations(V, scene, time_budget=None, **options)
    whole = time.perf_counter() - start
    budget = 0.1 * whole  # a tenth of the unbounded search, whatever the machine's speed
    start = time.perf_counter()
    with pytest.raises(BudgetExhaustedError, match="not a proof"):
        plan_durations(V, scene, time_budget=budget, **options)
    assert time.perf_counter() - start < budget + 1.0  # one evaluation past the deadline at most


def test_reproducer_answers_within_the_budget(repro):
    """plan_for_rollout shares one budget over its margins: the whole call stays within it."""
    scene, V = repro
    start = time.perf_counter()
    with pytest.raises(InfeasibleError) as info:
        plan_for_rollout(V, scene, time_budget=2.0)
    elapsed = time.perf_counter() - start
    assert elapsed < 2.0 + 0.5
    if isinstance(info.value, BudgetExhaustedError):
        assert "ran out of its budget (2 s)" in str(info.value)
    # the verdict of the rollout paths names the planner, within the budget too
    start = time.perf_counter()
    plan, verdict = plan_verdict(V, scene, time_budget=1.0)
    assert time.perf_counter() - start < 1.0 + 1.0
    assert plan is None and verdict.cause == "planner"
    assert not verdict.durations_feasible and verdict.detail


def test_a_feasible_plan_is_unchanged_by_a_generous_budget():
    """The budget only stops searches: on flat_walk the plan is the same with and without it."""
    scene = scenarios.load("flat_walk")
    V = planning.initial_waypoints(scene)
    bounded = plan_durations(V, scene, time_budget=60.0, max_evaluations=100_000)
    free = plan_durations(V, scene, time_budget=None)
    np.testing.assert_array_equal(bounded.durations, free.durations)
    assert bounded.evaluations == free.evaluations


def test_one_evaluation_budget_is_shared_by_the_margins(repro, monkeypatch):
    """The margins' searches draw on one budget: their evaluations together stay within it."""
    import dcm_gym.timing.search as search

    scene, V = repro
    made = []
    single, many = search.evaluate_problem, search.evaluate_problem_many

    def counted_single(problem, durations, dt):
        result = single(problem, durations, dt)  # raises once the budget is spent
        made.append(dt)
        return result

    def counted_many(problem, candidates, dt):
        results = many(problem, candidates, dt)
        made.extend([dt] * len(results))
        return results

    monkeypatch.setattr(search, "evaluate_problem", counted_single)
    monkeypatch.setattr(search, "evaluate_problem_many", counted_many)
    with pytest.raises(BudgetExhaustedError, match="searched before: no torso check; .*0.03 m"):
        plan_for_rollout(V, scene, time_budget=None, max_evaluations=500)
    # the plain search, the re-checks of its durations and the capped margins (400 each)
    # share the 500
    assert 400 < len(made) <= 500
