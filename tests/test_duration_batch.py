"""Batched duration evaluations and the re-check of a plan's durations (the planner's speed-ups).

``evaluate_problem_many`` checks the duration search's candidates for one phase in one batch
per stance; each result must be the one-at-a-time evaluation's (the single path is checked
against brute force in tests/test_durations.py). ``confirm_durations`` re-checks a plan's
durations with a stricter checker; its verdict is compared with ``evaluate_durations`` run
directly with that checker.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dcm_gym import planning, scenarios
from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.timing import (
    TimingSettings,
    confirm_durations,
    evaluate_durations,
    plan_durations,
)
from dcm_gym.timing.evaluate import evaluate_problem, evaluate_problem_many
from dcm_gym.timing.phases import make_problem


@pytest.mark.parametrize("name", ["flat_walk", "wall_support"])
def test_batched_evaluations_equal_one_at_a_time(name):
    scene = scenarios.load(name)
    V = planning.initial_waypoints(scene)
    seed = 3
    rng = np.random.default_rng(seed)
    candidates = rng.uniform(0.1, 1.5, size=(6, scene.n_waypoints - 1))
    problem = make_problem(V, scene, TimingSettings().bounded(scene))
    batch = evaluate_problem_many(problem, candidates, 0.01)
    assert problem.evaluations == 6
    for tau, ev in zip(candidates, batch, strict=True):
        # a new problem each: the batch's own problem would answer from its masks cache
        one = evaluate_problem(make_problem(V, scene, TimingSettings().bounded(scene)), tau, 0.01)
        np.testing.assert_array_equal(ev.durations, tau)
        assert ev.violation == one.violation, f"seed {seed}"
        np.testing.assert_array_equal(ev.phase_violation, one.phase_violation)
        assert ev.lift_off == one.lift_off and ev.touch_down == one.touch_down
    # the candidates differ, and so do their switch times: a batch that mixed them would not
    assert len({ev.lift_off for ev in batch}) == 6


class NoLateSamples(WrenchFeasibility):
    """A stricter checker: every CoM sample ahead of x = x_cut fails."""

    def __init__(self, robot, x_cut: float) -> None:
        super().__init__(robot)
        self.x_cut = x_cut

    def feasible_batch(self, X, stance, W, backend=None):
        ok = super().feasible_batch(X, stance, W, backend=backend)
        return ok & (np.asarray(X)[:, 0] < self.x_cut)


def test_confirm_durations_agrees_with_a_direct_evaluation():
    scene = scenarios.load("flat_walk")
    V = planning.initial_waypoints(scene)
    plan = plan_durations(V, scene)
    same = confirm_durations(plan, V, scene, feasibility=WrenchFeasibility(scene.robot))
    assert same is not None
    np.testing.assert_array_equal(same.durations, plan.durations)
    # a checker that refuses the end of the walk: the durations no longer pass
    x_end = float(plan.trajectory.sample(np.array([plan.trajectory.duration])).com[0, 0])
    strict = NoLateSamples(scene.robot, x_cut=x_end - 0.05)
    assert confirm_durations(plan, V, scene, feasibility=strict) is None
    direct = evaluate_durations(V, scene, plan.durations, feasibility=strict, dt=0.0025)
    assert not direct.feasible
    # a checker that refuses nothing the walk reaches: they pass
    loose = NoLateSamples(scene.robot, x_cut=x_end + 1.0)
    kept = confirm_durations(plan, V, scene, feasibility=loose)
    assert kept is not None
    assert evaluate_durations(V, scene, kept.durations, feasibility=loose, dt=0.0025).feasible


def test_a_batch_takes_only_the_candidates_the_time_left_holds():
    """At the last batch's rate, a batch evaluates what fits before the deadline, else raises."""
    import time

    from dcm_gym.errors import BudgetExhaustedError

    scene = scenarios.load("flat_walk")
    V = planning.initial_waypoints(scene)
    problem = make_problem(V, scene, TimingSettings().bounded(scene))
    candidates = np.full((6, scene.n_waypoints - 1), 0.5)
    problem.seconds_per_evaluation = 10.0  # as if each evaluation took 10 s
    problem.deadline = time.perf_counter() + 25.0  # room for two and a half
    assert len(evaluate_problem_many(problem, candidates, 0.01)) == 2
    assert problem.evaluations == 2
    problem.seconds_per_evaluation = 10.0
    problem.deadline = time.perf_counter() + 5.0  # not even one
    with pytest.raises(BudgetExhaustedError):
        evaluate_problem_many(problem, candidates, 0.01)
    assert problem.evaluations == 2


def test_the_masks_cache_answers_as_a_new_problem_at_another_margin_and_step():
    """A problem re-asked at another switch margin or step equals a new problem asked so.

    The search relaxes the margin on the same problem (its masks cache answers the points it
    has seen) and refines the step; the durations are drawn until the two margins disagree
    on one of them, so an answer assembled at the wrong margin (or a cache that ignores the
    step) would differ.
    """
    scene = scenarios.load("wall_support")
    V = planning.initial_waypoints(scene)
    rng = np.random.default_rng(5)
    candidates = rng.uniform(0.1, 1.5, size=(12, scene.n_waypoints - 1))

    def fresh(margin: float, tau, dt: float):
        settings = TimingSettings(switch_margin=margin).bounded(scene)
        return evaluate_problem(make_problem(V, scene, settings), tau, dt)

    problem = make_problem(V, scene, TimingSettings(switch_margin=0.05).bounded(scene))
    first = evaluate_problem_many(problem, candidates, 0.01)
    assert len(problem.masks_cache) == 12
    problem.settings = dataclasses.replace(problem.settings, switch_margin=0.0)
    again = evaluate_problem_many(problem, candidates, 0.01)
    assert len(problem.masks_cache) == 12  # every one answered from the cache
    differ = 0
    for tau, wide, narrow in zip(candidates, first, again, strict=True):
        for ev, margin in ((wide, 0.05), (narrow, 0.0)):
            truth = fresh(margin, tau, 0.01)
            assert ev.violation == truth.violation
            np.testing.assert_array_equal(ev.phase_violation, truth.phase_violation)
            assert ev.lift_off == truth.lift_off and ev.touch_down == truth.touch_down
        differ += (wide.violation, wide.lift_off, wide.touch_down) != (
            narrow.violation,
            narrow.lift_off,
            narrow.touch_down,
        )
    assert differ >= 1, "no drawn durations where the margin matters: the test shows nothing"
    fine = evaluate_problem(problem, candidates[0], 0.0025)
    truth = fresh(0.0, candidates[0], 0.0025)
    assert len(problem.masks_cache) == 13
    assert fine.violation == truth.violation and fine.check_dt == truth.check_dt
    np.testing.assert_array_equal(fine.phase_violation, truth.phase_violation)
