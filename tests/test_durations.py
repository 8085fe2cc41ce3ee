"""Duration planner: plans re-checked at 1 ms with the piqp path, clean failures, bad input.

The independent truth for feasibility is the per-point piqp QP (34)-(35)
(``WrenchFeasibility.dynamically_feasible``), not the batch polytope path the planner uses, with
the CoM wrench and the kinematic reach test written out plainly here.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.errors import (
    DcmGymError,
    InfeasibleError,
    InvalidArgumentError,
    NonFiniteError,
    OutOfRangeError,
    ScenarioError,
    ShapeError,
)
from dcm_gym.scenarios import load, scenario_from_dict
from dcm_gym.timing import TimingSettings, evaluate_durations, plan_durations, plan_report
from dcm_gym.timing.evaluate import choose_switch
from dcm_gym.timing.phases import PhaseSpec

CHECK_STEP = 0.001  # s


def _rest_vrps(scenario):
    from dcm_gym.planning.rest import rest_vrps

    return rest_vrps(scenario)


@pytest.fixture(scope="module")
def toro():
    scenario = load("toro_hemisphere")
    V = _rest_vrps(scenario)[np.asarray(scenario.waypoint_stances)]
    return scenario, V


@pytest.fixture(scope="module")
def flat():
    scenario = load("flat_walk")
    V = _rest_vrps(scenario)[np.asarray(scenario.waypoint_stances)]
    return scenario, V


def _contact_ids(stance):
    return frozenset(c.key for c in stance.contacts)


def _recheck(plan, scenario, V, min_swing_time):
    """Plain re-check of a plan at 1 ms: schedule structure, swings, kinematics, piqp dynamics."""
    robot = scenario.robot
    ws = np.asarray(scenario.waypoint_stances)
    stances = scenario.stances
    tau = plan.durations
    assert tau.shape == (ws.size - 1,)
    assert np.all(tau >= scenario.t_min - 1e-12) and np.all(tau <= scenario.t_max + 1e-12)
    assert math.isclose(plan.duration, float(np.sum(tau)), rel_tol=1e-12)
    np.testing.assert_allclose(plan.trajectory.V, V)
    np.testing.assert_allclose(plan.trajectory.durations, tau)

    times = np.append(np.arange(0.0, plan.duration, CHECK_STEP), plan.duration)
    starts = np.concatenate(([0.0], np.cumsum(tau)))
    sample = plan.trajectory.sample(times)
    checker = WrenchFeasibility(robot)
    gravity = np.array([0.0, 0.0, -robot.gravity])
    b2 = robot.b**2

    active_prev = None
    phase_prev = -1
    order = {"A": 0, "I": 1, "B": 2}
    present_since: dict[bytes, float] = {}
    first_seen: dict[bytes, float] = {}
    last_seen: dict[bytes, float] = {}
    for t, x, v in zip(times, sample.com, sample.vrp, strict=True):
        phase = min(int(np.searchsorted(starts[1:-1], t, side="right")), tau.size - 1)
        stance = plan.stance_at(t)
        ids = _contact_ids(stance)
        a = _contact_ids(stances[ws[phase]])
        b = _contact_ids(stances[ws[phase + 1]])
        role = "A" if ids == a else "B" if ids == b else "I" if ids == (a & b) else None
        assert role is not None, f"t={t:.3f}: active stance is neither A, B nor A ∩ B"
        if phase == phase_prev:  # A -> A∩B -> B, never back
            assert order[role] >= order[active_prev] or ids == a == b
        phase_prev, active_prev = phase, role
        for key in ids:
            first_seen.setdefault(key, t)
            last_seen[key] = t
            present_since.setdefault(key, t)

        # kinematics: every CoM-to-contact distance within the reach of its kind
        for contact in stance.contacts:
            lo, hi = robot.reach[contact.kind]
            dist = float(np.linalg.norm(x - contact.position))
            assert lo - 1e-9 <= dist <= hi + 1e-9, f"t={t:.3f}: reach of {contact.name}"
        # dynamics: wrench [m (x - v)/b^2 - m g; 0] (NOTES.md), piqp QP (34)
        wrench = np.zeros(6)
        wrench[:3] = robot.mass * (x - v) / b2 - robot.mass * gravity
        assert checker.dynamically_feasible(x, stance, wrench), f"t={t:.3f}: wrench infeasible"

    # swings: the schedule's contact gaps match plan.swings, each long enough
    key_of = {c.name: c.key for s in stances for c in s.contacts}
    for swing in plan.swings:
        if swing.lift_off is not None:
            assert last_seen[key_of[swing.from_contact]] <= swing.lift_off + 1e-9
            assert last_seen[key_of[swing.from_contact]] >= swing.lift_off - CHECK_STEP - 1e-9
        if swing.touch_down is not None:
            assert first_seen[key_of[swing.to_contact]] >= swing.touch_down - 1e-9
            assert first_seen[key_of[swing.to_contact]] <= swing.touch_down + CHECK_STEP + 1e-9
        if swing.touch_down is not None:  # a limb free from the start swings from t = 0
            start = 0.0 if swing.lift_off is None else swing.lift_off
            assert swing.touch_down - start >= min_swing_time - 1e-9
    # one switch per phase with different stances, inside that phase
    changing = [
        i
        for i in range(ws.size - 1)
        if _contact_ids(stances[ws[i]]) != _contact_ids(stances[ws[i + 1]])
    ]
    assert [s.phase for s in plan.switches] == changing
    for s in plan.switches:
        for t in (s.lift_off, s.touch_down):
            if t is not None:
                assert starts[s.phase] - 1e-12 <= t <= starts[s.phase + 1] + 1e-12
        if s.lift_off is not None and s.touch_down is not None:
            assert s.lift_off <= s.touch_down


@pytest.mark.parametrize("fixture", ["toro", "flat"])
def test_plan_is_feasible_at_1ms_with_piqp(fixture, request):
    scenario, V = request.getfixturevalue(fixture)
    plan = plan_durations(V, scenario, min_swing_time=0.4)
    _recheck(plan, scenario, V, 0.4)
    report = plan_report(plan)
    assert report["planner_seconds"] > 0.0
    assert math.isclose(report["motion_duration"], plan.duration)
    assert report["paper_planner_seconds"] == 1.7 and report["paper_motion_duration"] == 3.8


@pytest.mark.slow
@pytest.mark.parametrize("name", ["stairs_up", "wall_support"])
def test_other_shipped_scenarios_plan_feasibly(name):
    scenario = load(name)
    V = _rest_vrps(scenario)[np.asarray(scenario.waypoint_stances)]
    plan = plan_durations(V, scenario, min_swing_time=0.4)
    _recheck(plan, scenario, V, 0.4)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 5])
def test_generated_scenarios_plan_feasibly_or_fail_cleanly(seed):
    from dcm_gym.scenarios import generate

    scenario = generate(seed)
    V = _rest_vrps(scenario)[np.asarray(scenario.waypoint_stances)]
    try:
        plan = plan_durations(V, scenario, min_swing_time=0.4)
    except InfeasibleError as error:
        assert error.report["violation"] > 0.0 and error.report["failures"]
        return
    _recheck(plan, scenario, V, 0.4)


def test_plan_without_shortening_keeps_feasible_first_guess(toro):
    scenario, V = toro
    plan = plan_durations(V, scenario, shorten=False, initial_duration=0.7, min_swing_time=0.6)
    _recheck(plan, scenario, V, 0.6)


def test_search_repairs_an_infeasible_first_guess(toro):
    scenario, V = toro
    # all phases at t_min leave the right foot too little swing time: the sweeps must lengthen
    first = evaluate_durations(V, scenario, np.full(6, scenario.t_min), min_swing_time=0.6)
    assert not first.feasible and any("swing" in f for f in first.failures)
    plan = plan_durations(
        V, scenario, initial_duration=scenario.t_min, shorten=False, min_swing_time=0.6
    )
    assert plan.sweeps >= 1
    _recheck(plan, scenario, V, 0.6)


@pytest.mark.slow
def test_restarts_find_durations_the_first_search_misses():
    # stairs_up's rest VRPs from 0.5 s per phase: the coordinate search stalls with one
    # infeasible sample; a restart from another first guess finds a plan the 1 ms piqp
    # re-check accepts
    scenario = load("stairs_up")
    V = _rest_vrps(scenario)[np.asarray(scenario.waypoint_stances)]
    with pytest.raises(InfeasibleError):
        plan_durations(V, scenario, initial_duration=0.5, restart_durations=())
    plan = plan_durations(V, scenario, initial_duration=0.5)
    _recheck(plan, scenario, V, 0.4)
    with pytest.raises(DcmGymError, match="restart_durations"):
        plan_durations(V, scenario, restart_durations=(0.5, -1.0))


def _step_scenario(min_extent=0.05):
    """Stance {L, R} -> {L, R'} inside one phase: lift-off and touch-down in the same phase."""
    foot = {"kind": "foot", "normal": [0, 0, 1], "half_extents": [0.11, min_extent]}
    return scenario_from_dict(
        {
            "name": "one_step",
            "robot": {"mass": 60.0, "delta_z": 0.85, "reach": {"foot": [0.5, 1.1]}},
            "interpolation": 5,
            "t_min": 0.1,
            "t_max": 5.0,
            "contacts": {
                "L": {**foot, "position": [0.0, 0.1, 0.0]},
                "R": {**foot, "position": [0.0, -0.1, 0.0]},
                "R2": {**foot, "position": [0.3, -0.1, 0.0]},
            },
            "stances": [["L", "R"], ["L", "R2"]],
            "waypoint_stances": [0, 0, 1],
        }
    )


def test_step_with_lift_off_and_touch_down_in_one_phase():
    scenario = _step_scenario()
    # VRPs: midway between the feet, over the left foot, midway after the step
    V = np.array([[0.0, 0.0, 0.85], [0.0, 0.1, 0.85], [0.15, 0.0, 0.85]])
    plan = plan_durations(V, scenario, min_swing_time=0.5)
    (switch,) = plan.switches
    assert switch.phase == 1 and switch.broken == ("R",) and switch.made == ("R2",)
    assert switch.touch_down - switch.lift_off >= 0.5 - 1e-9
    _recheck(plan, scenario, V, 0.5)


def test_impossible_vrps_fail_cleanly(toro):
    scenario, V = toro
    far = V.copy()
    far[2:5, 0] += 3.0  # VRPs of the middle waypoints far outside every support
    with pytest.raises(InfeasibleError) as info:
        plan_durations(far, scenario, max_sweeps=1, grid_size=4)
    message = str(info.value)
    assert "phase" in message and "infeasible" in message
    assert info.value.report["violation"] > 0.0
    assert any("kinematically infeasible" in k for k in info.value.report["failure_kinds"])


def test_impossible_swing_fails_cleanly():
    scenario = _step_scenario()
    V = np.array([[0.0, 0.0, 0.85], [0.0, 0.1, 0.85], [0.15, 0.0, 0.85]])
    with pytest.raises(InfeasibleError, match="min_swing_time"):
        plan_durations(V, scenario, min_swing_time=6.0)


def test_stances_without_common_contact_fail_cleanly():
    foot = {"kind": "foot", "normal": [0, 0, 1], "half_extents": [0.11, 0.05]}
    scenario = scenario_from_dict(
        {
            "name": "jump",
            "robot": {"mass": 60.0, "delta_z": 0.85},
            "contacts": {
                "L": {**foot, "position": [0.0, 0.1, 0.0]},
                "R": {**foot, "position": [0.0, -0.1, 0.0]},
                "L2": {**foot, "position": [0.3, 0.1, 0.0]},
                "R2": {**foot, "position": [0.3, -0.1, 0.0]},
            },
            "stances": [["L", "R"], ["L2", "R2"]],
            "waypoint_stances": [0, 1],
        }
    )
    V = np.array([[0.0, 0.0, 0.85], [0.3, 0.0, 0.85]])
    with pytest.raises(InfeasibleError, match="share no contact"):
        plan_durations(V, scenario)


class _FakeScenario:
    """Duck-typed scenario whose waypoints refer to a stance it does not have."""

    def __init__(self, base, waypoint_stances):
        self.name = "fake"
        self.stances = base.stances
        self.waypoint_stances = np.asarray(waypoint_stances)
        self.robot = base.robot
        self.interpolation = base.interpolation
        self.t_min, self.t_max = base.t_min, base.t_max


def test_bad_input_is_rejected(toro):
    scenario, V = toro
    with pytest.raises(ShapeError, match="V"):
        plan_durations(V[:-1], scenario)
    with pytest.raises(ShapeError, match="V"):
        plan_durations(V[:, :2], scenario)
    bad = V.copy()
    bad[3, 1] = np.nan
    with pytest.raises(NonFiniteError, match="V"):
        plan_durations(bad, scenario)
    with pytest.raises(NonFiniteError, match="xi_f"):
        plan_durations(V, scenario, xi_f=[0.0, np.inf, 0.9])
    with pytest.raises(ShapeError, match="x_s"):
        plan_durations(V, scenario, x_s=[0.0, 0.9])
    with pytest.raises(OutOfRangeError, match="dt"):
        plan_durations(V, scenario, dt=0.02)
    with pytest.raises(OutOfRangeError, match="min_swing_time"):
        plan_durations(V, scenario, min_swing_time=-0.1)
    with pytest.raises(OutOfRangeError, match="t_max"):
        plan_durations(V, scenario, t_min=1.0, t_max=0.5)
    with pytest.raises(InvalidArgumentError, match="scenario"):
        plan_durations(V, object())
    # waypoints that leave the scenario's stances
    with pytest.raises(ScenarioError, match="waypoint_stances"):
        plan_durations(V, _FakeScenario(scenario, [0, 0, 1, 1, 2, 3, 4]))
    with pytest.raises(ScenarioError, match="waypoint_stances"):
        plan_durations(V, _FakeScenario(scenario, [0, 0, 1, -1, 2, 3, 3]))
    with pytest.raises(ShapeError, match="durations"):
        evaluate_durations(V, scenario, [0.5, 0.5])
    with pytest.raises(OutOfRangeError, match="durations"):
        evaluate_durations(V, scenario, [0.5, 0.5, 0.0, 0.5, 0.5, 0.5])
    with pytest.raises(InvalidArgumentError, match="durations"):
        evaluate_durations(V, scenario, ["a"] * 6)
    with pytest.raises(NonFiniteError, match="durations"):
        evaluate_durations(V, scenario, [0.5, np.nan, 0.5, 0.5, 0.5, 0.5])
    with pytest.raises(InvalidArgumentError, match="max_sweeps"):
        plan_durations(V, scenario, max_sweeps=1.5)
    with pytest.raises(OutOfRangeError, match="duration_safety"):
        plan_durations(V, scenario, duration_safety=0.5)


def test_one_settings_object_equals_the_keyword_options(toro):
    scenario, V = toro
    settings = TimingSettings(shortest_duration=scenario.t_min, restart_durations=[1.0])
    assert settings.restart_durations == (1.0,)
    by_object = plan_durations(V, scenario, settings=settings)
    by_keywords = plan_durations(
        V, scenario, shortest_duration=scenario.t_min, restart_durations=(1.0,)
    )
    np.testing.assert_array_equal(by_object.durations, by_keywords.durations)
    assert by_object.evaluations == by_keywords.evaluations
    # keywords override the object's fields; unknown ones are unknown keyword arguments
    plain = plan_durations(V, scenario, settings=settings, shortest_duration=0.3)
    np.testing.assert_array_equal(plain.durations, plan_durations(V, scenario).durations)
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        plan_durations(V, scenario, bogus=1)
    with pytest.raises(TypeError, match="'shorten'"):
        evaluate_durations(V, scenario, np.full(6, 0.5), shorten=False)
    with pytest.raises(InvalidArgumentError, match="settings"):
        plan_durations(V, scenario, settings={"dt": 0.01})
    with pytest.raises(OutOfRangeError, match="switch_margin"):
        TimingSettings(switch_margin=-0.01)
    with pytest.raises(InvalidArgumentError, match="restart_durations"):
        TimingSettings(restart_durations=0.5)


def test_old_module_paths_name_the_same_planner():
    import dcm_gym.timing as timing
    from dcm_gym import planning
    from dcm_gym.planning import durations, durations_plan

    assert durations.plan_durations is planning.plan_durations is timing.plan_durations
    assert durations_plan.DurationPlan is planning.DurationPlan is timing.DurationPlan
    assert durations.evaluate_durations is timing.evaluate_durations


def test_schedule_queries_reject_times_outside_the_motion(toro):
    scenario, V = toro
    plan = plan_durations(V, scenario, shorten=False)
    with pytest.raises(OutOfRangeError, match="times"):
        plan.stance_at(plan.duration + 0.5)
    with pytest.raises(OutOfRangeError, match="times"):
        plan.stance_at(-0.1)
    with pytest.raises(NonFiniteError):
        plan.stance_at(float("nan"))
    with pytest.raises(InvalidArgumentError, match="plan"):
        plan_report({"planner_seconds": 1.0})
    # the schedule covers the motion without gaps
    segments = plan.contact_schedule
    assert segments[0].start == 0.0
    assert math.isclose(segments[-1].end, plan.duration)
    for prev, nxt in itertools.pairwise(segments):
        assert prev.end == nxt.start


# ------------------------------------------------------------------------ switch-time search


def _brute_force_switch(fa, fi, fb, margin, both, broken, made, step, min_swing, within):
    """Least number of infeasible samples over all switch choices, by plain enumeration."""
    k = len(fa)
    best = math.inf
    for lift in range(k):
        for touch in range(k):
            if not broken and lift != touch:
                continue
            if touch < lift:
                continue
            bad = 0
            for j in range(k):
                if j < lift + margin and not fa[j]:
                    bad += 1
                if both and lift - margin <= j < touch + margin and not fi[j]:
                    bad += 1
                if j >= touch - margin and not fb[j]:
                    bad += 1
            if both and within and min_swing > 0:
                bad += max(0.0, min_swing - (touch - lift) * step) / step
            best = min(best, bad)
    return best


@settings(max_examples=60, deadline=None)
@given(
    masks=st.integers(min_value=3, max_value=14).flatmap(
        lambda k: st.tuples(*[st.lists(st.booleans(), min_size=k, max_size=k)] * 3)
    ),
    margin=st.integers(min_value=0, max_value=2),
    kind=st.sampled_from(["break", "make", "both"]),
)
def test_switch_choice_matches_brute_force(masks, margin, kind):
    fa, fi, fb = (np.array(m, dtype=bool) for m in masks)
    broken = (0,) if kind in ("break", "both") else ()
    made = (1,) if kind in ("make", "both") else ()
    spec = PhaseSpec(0, 0, 1, None, None, None, broken, made, False, False, kind == "both")
    step, min_swing = 0.01, 0.03
    if kind == "make":  # the swing support equals the start stance
        fi = fa
    if kind == "break":  # ... or the end stance
        fi = fb
    got, lift, touch = choose_switch(
        spec, {"before": fa, "swing": fi, "after": fb}, step, margin, min_swing
    )
    if kind == "make":
        want = _brute_force_switch(fa, fi, fb, margin, False, (), made, step, 0, False)
        assert lift is None
    elif kind == "break":
        # lift-off index l: A before l + m, B (= swing support) from l - m on
        want = min(
            sum(1 for j in range(len(fa)) if j < lo + margin and not fa[j])
            + sum(1 for j in range(len(fa)) if j >= lo - margin and not fb[j])
            for lo in range(len(fa))
        )
        assert touch is None
    else:
        want = _brute_force_switch(fa, fi, fb, margin, True, broken, made, step, min_swing, True)
    assert got == pytest.approx(want)
