"""Plan assembly: a :class:`~dcm_gym.timing.plan.DurationPlan` from a feasible evaluation.

From the durations ``τ`` (Section IV) and the switch samples found by
:mod:`dcm_gym.timing.evaluate`, :func:`make_plan` builds the stance switches, the merged
contact schedule and the swing intervals handed to a whole-body controller (reference [16]);
:func:`infeasible_error` is the report when no durations give a feasible motion, telling
kinematic from dynamic failures (``FEASIBLE(x, σ, w)`` of Section V).
"""

from __future__ import annotations

import time

import numpy as np

from dcm_gym.contacts import Stance, com_wrench
from dcm_gym.errors import InfeasibleError
from dcm_gym.timing.evaluate import DurationEvaluation, phase_samples
from dcm_gym.timing.phases import Problem, label
from dcm_gym.timing.plan import (
    DurationPlan,
    PhaseSwitch,
    ScheduleSegment,
    SwingInterval,
    contact_label,
)
from dcm_gym.timing.settings import MAX_SAMPLE_STEP

__all__ = ["infeasible_error", "make_plan"]


def make_plan(
    problem: Problem, ev: DurationEvaluation, started: float, sweeps: int
) -> DurationPlan:
    """The plan of the feasible evaluation ``ev`` (``started``: ``perf_counter`` at the start)."""
    switches = []
    stances = problem.scenario.stances
    segments: list[tuple[float, float, Stance, int | None]] = []
    starts = ev.trajectory.phase_start_times
    for spec in problem.phases:
        t0, t1 = float(starts[spec.index]), float(starts[spec.index + 1])
        if spec.swing is None:
            segments.append((t0, t1, spec.before, spec.from_stance))
            continue
        lift, touch = ev.lift_off[spec.index], ev.touch_down[spec.index]
        switches.append(
            PhaseSwitch(
                phase=spec.index,
                from_stance=spec.from_stance,
                to_stance=spec.to_stance,
                lift_off=lift,
                touch_down=touch,
                broken=tuple(label(problem, c) for c in spec.broken),
                made=tuple(label(problem, c) for c in spec.made),
            )
        )
        a_end = lift if lift is not None else touch
        b_start = touch if touch is not None else lift
        segments.append((t0, a_end, spec.before, spec.from_stance))
        segments.append((a_end, b_start, spec.swing, None))
        segments.append((b_start, t1, spec.after, spec.to_stance))
    merged: list[list] = []
    for t0, t1, stance, idx in segments:
        if merged and merged[-1][2].key == stance.key:
            merged[-1][1] = t1
        elif t1 > t0 or not merged:
            merged.append([t0, t1, stance, idx])
    schedule = []
    for t0, t1, stance, idx in merged:
        if idx is None:  # a swing support that happens to equal a scenario stance
            idx = next((j for j, s in enumerate(stances) if s.key == stance.key), None)
        schedule.append(
            ScheduleSegment(
                start=float(t0),
                end=float(t1),
                stance=stance,
                stance_index=idx,
                contacts=tuple(contact_label(c) for c in stance.contacts),
            )
        )
    swings = []
    for s in problem.swings:
        lift = None if s.lift_phase is None else ev.lift_off[s.lift_phase]
        touch = None if s.touch_phase is None else ev.touch_down[s.touch_phase]
        swings.append(
            SwingInterval(
                from_contact=None if s.broken_contact is None else label(problem, s.broken_contact),
                to_contact=None if s.made_contact is None else label(problem, s.made_contact),
                lift_off=lift,
                touch_down=touch,
                from_position=(
                    None
                    if s.broken_contact is None
                    else problem.contacts[s.broken_contact].position.copy()
                ),
                to_position=(
                    None
                    if s.made_contact is None
                    else problem.contacts[s.made_contact].position.copy()
                ),
            )
        )
    return DurationPlan(
        durations=ev.durations.copy(),
        switches=tuple(switches),
        swings=tuple(swings),
        contact_schedule=tuple(schedule),
        trajectory=ev.trajectory,
        planner_seconds=time.perf_counter() - started,
        check_dt=ev.check_dt,
        evaluations=problem.evaluations,
        sweeps=sweeps,
        scenario_name=str(getattr(problem.scenario, "name", "")),
        switch_margin=problem.settings.switch_margin,
        min_swing_time=problem.settings.min_swing_time,
    )


def infeasible_error(problem: Problem, ev: DurationEvaluation, dt: float) -> InfeasibleError:
    """The error for the best infeasible evaluation ``ev`` (at step ``dt``), with ``.report``."""
    kinds = _failure_kinds(problem, ev)
    t_min, t_max = problem.settings.t_min, problem.settings.t_max
    lines = [
        f"no phase durations in [{t_min:g}, {t_max:g}] s give a feasible motion "
        f"for scenario {getattr(problem.scenario, 'name', '')!r} "
        f"(best found: durations {np.round(ev.durations, 3).tolist()} s, "
        f"infeasible time {ev.violation:.3f} s at dt = {dt:g} s):"
    ]
    lines += [f"  - {f}" for f in ev.failures]
    lines += [f"  - {k}" for k in kinds]
    err = InfeasibleError("\n".join(lines))
    err.report = {
        "durations": ev.durations.tolist(),
        "violation": ev.violation,
        "phase_violation": ev.phase_violation.tolist(),
        "swing_deficit": ev.swing_deficit.tolist(),
        "failures": list(ev.failures),
        "failure_kinds": kinds,
        "evaluations": problem.evaluations,
    }
    return err


def _failure_kinds(problem: Problem, ev: DurationEvaluation) -> list[str]:
    """Tell kinematic from dynamic failures at the failing phases' waypoint-stance samples."""
    out = []
    traj = ev.trajectory
    starts = traj.phase_start_times
    checker = problem.checker
    for spec in problem.phases:
        if ev.phase_violation[spec.index] <= 0.0:
            continue
        t = starts[spec.index] + phase_samples(float(ev.durations[spec.index]), MAX_SAMPLE_STEP)
        s = traj.sample(np.minimum(t, traj.duration))
        w = com_wrench(s.com, s.vrp, problem.robot)
        for role, stance, index in (
            ("start", spec.before, spec.from_stance),
            ("end", spec.after, spec.to_stance),
        ):
            kin = np.asarray(checker.kinematically_feasible_batch(s.com, stance), dtype=bool)
            dyn = np.asarray(checker.dynamically_feasible_batch(s.com, stance, w), dtype=bool)
            out.append(
                f"phase {spec.index} {role} stance {index}: "
                f"kinematically infeasible at {int(np.count_nonzero(~kin))}/{kin.size} samples, "
                f"dynamically infeasible at {int(np.count_nonzero(~dyn))}/{dyn.size}"
            )
            if spec.swing is None:
                break
    return out
