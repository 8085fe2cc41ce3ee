"""Duration planner: phase durations and stance switch times of a feasible motion.

Given VRP waypoints ``V`` (Section V) and a scenario (stances, waypoint-to-stance map, robot),
this module finds the transition phase durations ``τ = [T_1..T_{n-1}]`` in ``[t_min, t_max]``
(Section IV) and the lift-off / touch-down times inside every phase whose stances differ, such
that the CoM trajectory of Section III, sampled at least every 10 ms, is kinematically and
dynamically feasible (Section V, ``FEASIBLE(x, σ, w)`` with ``w = [m (x - v)/b² - m g; 0]``) for
the stance active at each sample. It follows the transition planner of the paper's reference
[16]: a per-phase search over each duration, re-validating the complete trajectory after every
change because one duration moves every CoM waypoint (eq. (30)).

Stance model of a phase i (waypoint i of stance A to waypoint i + 1 of stance B):
``A`` on ``[0, lift_off)``, the swing support ``A ∩ B`` on ``[lift_off, touch_down)`` and ``B`` on
``[touch_down, T_i]``. The contacts of ``A - B`` are broken at lift-off, those of ``B - A``
made at touch-down. A contact that is broken and later re-made (paired by kind, an identical
contact first, otherwise first broken first re-made) must stay in the air at least
``min_swing_time``, and a limb free from the start touches down no earlier than that.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import (
    as_float_array,
    as_point,
    as_points,
    finite_scalar,
    positive_scalar,
)
from dcm_gym.contacts import Contact, Stance, WrenchFeasibility, com_wrench
from dcm_gym.dcm import Trajectory
from dcm_gym.errors import (
    InfeasibleError,
    InvalidArgumentError,
    OutOfRangeError,
    ShapeError,
)
from dcm_gym.planning._checks import validate_scenario
from dcm_gym.planning.durations_plan import (
    DurationPlan,
    PhaseSwitch,
    ScheduleSegment,
    SwingInterval,
    contact_label,
    plan_report,
)

__all__ = [
    "plan_durations",
    "evaluate_durations",
    "DurationEvaluation",
    "DurationPlan",
    "PhaseSwitch",
    "ScheduleSegment",
    "SwingInterval",
    "plan_report",
    "MAX_SAMPLE_STEP",
]

#: Largest sampling step of the feasibility checks allowed by the planner, in s.
MAX_SAMPLE_STEP = 0.01

_COST_TOL = 1e-12


# ----------------------------------------------------------------------------------------------
# Problem set-up
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _PhaseSpec:
    """Static description of phase i (independent of the durations)."""

    index: int
    from_stance: int
    to_stance: int
    before: Stance
    swing: Stance | None  # None for a steady phase (same contacts at both ends)
    after: Stance
    broken: tuple[int, ...]  # indices into _Problem.contacts
    made: tuple[int, ...]
    pair_later: bool  # a contact broken here is re-made in a later phase
    pair_earlier: bool  # a contact made here was broken in an earlier phase
    pair_within: bool  # a contact broken here is re-made in this phase
    free_make: bool = False  # a contact made here by a limb in the air since the start


@dataclass(frozen=True)
class _Swing:
    broken_contact: int | None
    made_contact: int | None
    lift_phase: int | None
    touch_phase: int | None


@dataclass
class _Problem:
    V: np.ndarray
    xi_f: np.ndarray
    x_s: np.ndarray
    scenario: object
    robot: object
    interpolation: object
    checker: WrenchFeasibility
    t_min: float
    t_max: float
    min_swing_time: float
    switch_margin: float
    contacts: list[Contact]
    phases: list[_PhaseSpec]
    swings: list[_Swing]
    evaluations: int = 0


def _stance_keys(stance: Stance) -> list[bytes]:
    return [c.key for c in stance.contacts]


def _build_phases(scenario) -> tuple[list[Contact], list[_PhaseSpec], list[_Swing]]:
    """Classify phases, intersect stances and pair broken / made contacts."""
    stances = list(scenario.stances)
    ws = np.asarray(scenario.waypoint_stances)
    contacts: list[Contact] = []
    index_of: dict[bytes, int] = {}
    for stance in stances:
        for c in stance.contacts:
            if c.key not in index_of:
                index_of[c.key] = len(contacts)
                contacts.append(c)

    raw = []
    for i in range(ws.size - 1):
        a, b = int(ws[i]), int(ws[i + 1])
        sa, sb = stances[a], stances[b]
        ka, kb = _stance_keys(sa), _stance_keys(sb)
        broken = tuple(index_of[k] for k in ka if k not in kb)
        made = tuple(index_of[k] for k in kb if k not in ka)
        raw.append((i, a, b, sa, sb, broken, made))

    # Pair broken and re-made contacts (identical contact first, else same kind, FIFO).
    open_breaks: list[tuple[int, int]] = []  # (contact, phase)
    swings: list[_Swing] = []
    for i, _a, _b, _sa, _sb, broken, made in raw:
        for c in broken:
            open_breaks.append((c, i))
        for c in made:
            match = next((j for j, (bc, _) in enumerate(open_breaks) if bc == c), None)
            if match is None:
                kind = contacts[c].kind
                match = next(
                    (j for j, (bc, _) in enumerate(open_breaks) if contacts[bc].kind == kind),
                    None,
                )
            if match is None:
                swings.append(_Swing(None, c, None, i))
            else:
                bc, bp = open_breaks.pop(match)
                swings.append(_Swing(bc, c, bp, i))
    for bc, bp in open_breaks:
        swings.append(_Swing(bc, None, bp, None))

    phases = []
    for i, a, b, sa, sb, broken, made in raw:
        if not broken and not made:
            phases.append(_PhaseSpec(i, a, b, sa, None, sb, (), (), False, False, False))
            continue
        kb = set(_stance_keys(sb))
        common = [c for c in sa.contacts if c.key in kb]
        if common and not broken:
            swing = sa
        elif common and not made:
            swing = sb
        else:
            swing = Stance(common, name=f"{sa.name}&{sb.name}") if common else None
        if not common:
            raise InfeasibleError(
                f"phase {i}: stances {a} and {b} share no contact, so there is no support "
                "during the swing (the intersection of consecutive stances must be non-empty)"
            )
        paired = [s for s in swings if s.lift_phase is not None and s.touch_phase is not None]
        pair_later = any(s.lift_phase == i and s.touch_phase > i for s in paired)
        pair_earlier = any(s.touch_phase == i and s.lift_phase < i for s in paired)
        pair_within = any(s.lift_phase == i and s.touch_phase == i for s in paired)
        free_make = any(s.lift_phase is None and s.touch_phase == i for s in swings)
        phases.append(
            _PhaseSpec(
                i,
                a,
                b,
                sa,
                swing,
                sb,
                broken,
                made,
                pair_later,
                pair_earlier,
                pair_within,
                free_make,
            )
        )
    return contacts, phases, swings


def _make_problem(
    V,
    scenario,
    xi_f,
    x_s,
    t_min,
    t_max,
    min_swing_time,
    switch_margin,
    feasibility,
) -> _Problem:
    validate_scenario(scenario)
    n = int(np.asarray(scenario.waypoint_stances).size)
    V = as_points("V", V)
    if V.shape[0] != n:
        raise ShapeError(
            f"V: expected {n} waypoints (one per entry of scenario.waypoint_stances), "
            f"got shape {V.shape}"
        )
    xi_f = V[-1].copy() if xi_f is None else as_point("xi_f", xi_f)
    x_s = V[0].copy() if x_s is None else as_point("x_s", x_s)
    t_min = positive_scalar("t_min", scenario.t_min if t_min is None else t_min)
    t_max = positive_scalar("t_max", scenario.t_max if t_max is None else t_max)
    if t_max < t_min:
        raise OutOfRangeError(f"t_max: must be >= t_min = {t_min} s, got {t_max} s")
    min_swing_time = finite_scalar("min_swing_time", min_swing_time)
    if min_swing_time < 0.0:
        raise OutOfRangeError(f"min_swing_time: must be >= 0 s, got {min_swing_time}")
    switch_margin = finite_scalar("switch_margin", switch_margin)
    if switch_margin < 0.0:
        raise OutOfRangeError(f"switch_margin: must be >= 0 s, got {switch_margin}")
    if feasibility is None:
        feasibility = WrenchFeasibility(scenario.robot)
    elif not isinstance(feasibility, WrenchFeasibility):
        raise InvalidArgumentError(
            f"feasibility: expected a WrenchFeasibility, got {type(feasibility).__name__}"
        )
    contacts, phases, swings = _build_phases(scenario)
    for spec in phases:
        if spec.pair_within and min_swing_time + 2.0 * switch_margin > t_max:
            raise InfeasibleError(
                f"phase {spec.index}: a contact is broken and re-made inside the phase, which "
                f"needs min_swing_time + 2 switch_margin = "
                f"{min_swing_time + 2 * switch_margin:g} s > t_max = {t_max:g} s"
            )
    return _Problem(
        V=V,
        xi_f=xi_f,
        x_s=x_s,
        scenario=scenario,
        robot=scenario.robot,
        interpolation=scenario.interpolation,
        checker=feasibility,
        t_min=t_min,
        t_max=t_max,
        min_swing_time=min_swing_time,
        switch_margin=switch_margin,
        contacts=contacts,
        phases=phases,
        swings=swings,
    )


# ----------------------------------------------------------------------------------------------
# Evaluation of one duration vector
# ----------------------------------------------------------------------------------------------


@dataclass
class _PhaseResult:
    times: np.ndarray  # local sample times (k,)
    step: float
    masks: dict[str, np.ndarray]  # "before", "swing", "after" -> bool (k,)
    violation: float  # seconds of infeasible samples (after the best switch choice)
    lift_index: int | None
    touch_index: int | None
    failure: str  # empty when feasible


@dataclass(frozen=True)
class DurationEvaluation:
    """Feasibility of one duration vector (see :func:`evaluate_durations`).

    Attributes:
        durations: the phase durations, in s, (n - 1,).
        feasible: True when every sample is feasible and every swing is long enough.
        violation: infeasible time (s, summed over samples) plus swing-time deficits (s).
        phase_violation: per phase, the infeasible time in s, (n - 1,).
        swing_deficit: per paired swing, ``max(0, min_swing_time - swing time)`` in s.
        lift_off: per phase, the chosen lift-off time (s from the start) or ``None``.
        touch_down: per phase, the chosen touch-down time or ``None``.
        failures: human-readable description of each failing phase or swing.
        trajectory: the :class:`~dcm_gym.dcm.Trajectory` for ``durations``.
        check_dt: largest sampling step used, in s.
    """

    durations: np.ndarray
    feasible: bool
    violation: float
    phase_violation: np.ndarray
    swing_deficit: np.ndarray
    lift_off: tuple[float | None, ...]
    touch_down: tuple[float | None, ...]
    failures: tuple[str, ...]
    trajectory: Trajectory
    check_dt: float


def _phase_samples(T: float, dt: float) -> np.ndarray:
    k = max(2, int(math.ceil(T / dt - 1e-9)) + 1)
    return np.linspace(0.0, T, k)


def _run_lengths_best(mask: np.ndarray) -> int:
    """Index at the middle of the longest run of True in ``mask`` (mask has a True)."""
    idx = np.flatnonzero(mask)
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate(([0], breaks + 1))
    ends = np.concatenate((breaks, [idx.size - 1]))
    r = int(np.argmax(ends - starts))
    return int(idx[(starts[r] + ends[r]) // 2])


def _choose_switch(
    spec: _PhaseSpec,
    masks: dict[str, np.ndarray],
    step: float,
    margin: int,
    min_swing: float,
    earliest_touch: int = 0,
) -> tuple[float, int | None, int | None]:
    """Best lift-off / touch-down sample indices for a transition phase.

    Among the choices with the fewest infeasible samples, a lift-off paired with a later
    touch-down is taken as early as possible, a touch-down paired with an earlier lift-off as late
    as possible, others in the middle of their window (a free limb's touch-down at or after
    sample ``earliest_touch`` when possible).

    Returns ``(infeasible_count, lift_index, touch_index)``; ``lift_index`` is ``None`` when no
    contact is broken, ``touch_index`` when none is made.
    """
    bad_a = np.concatenate(([0], np.cumsum(~masks["before"])))
    bad_i = np.concatenate(([0], np.cumsum(~masks["swing"])))
    bad_b = np.concatenate(([0], np.cumsum(~masks["after"])))
    k = masks["before"].size
    j = np.arange(k)

    def count(bad, lo, hi):  # infeasible samples in [lo, hi)
        lo = np.clip(lo, 0, k)
        hi = np.clip(hi, 0, k)
        return np.where(hi > lo, bad[np.maximum(hi, lo)] - bad[lo], 0)

    if not spec.broken:  # only made contacts: A (= swing support) until touch-down, then B
        cost = count(bad_a, 0, j + margin) + count(bad_b, j - margin, k)
        best = cost.min()
        ok = cost <= best + _COST_TOL
        late = ok & (j >= earliest_touch)
        if spec.pair_earlier or not late.any():
            d = int(np.flatnonzero(ok)[-1])
        else:
            d = _run_lengths_best(late)
        return float(best), None, d
    if not spec.made:  # only broken contacts: A until lift-off, then B (= swing support)
        cost = count(bad_a, 0, j + margin) + count(bad_b, j - margin, k)
        best = cost.min()
        ok = cost <= best + _COST_TOL
        ll = int(np.flatnonzero(ok)[0]) if spec.pair_later else _run_lengths_best(ok)
        return float(best), ll, None
    # Both: A on [0, l + m), A ∩ B on [l - m, d + m), B on [d - m, k), l <= d. The count is
    # separable, P(l) + Q(d), plus the swing-time deficit (in samples) when a contact broken
    # here is re-made here; minimise over l <= d in chunks of d to bound memory.
    lift_part = bad_a[np.minimum(j + margin, k)] - bad_i[np.maximum(j - margin, 0)]
    touch_part = bad_i[np.minimum(j + margin, k)] + (bad_b[k] - bad_b[np.maximum(j - margin, 0)])
    need = min_swing / step if (spec.pair_within and min_swing > 0.0) else 0.0
    best, best_gap, best_l, best_d = math.inf, -1, 0, k - 1
    chunk = max(1, 1_000_000 // k)
    for d0 in range(0, k, chunk):
        dd = j[d0 : d0 + chunk, None]
        gap = dd - j[None, :]
        cost = touch_part[d0 : d0 + chunk, None] + lift_part[None, :].astype(float)
        if need > 0.0:
            cost = cost + np.maximum(0.0, need - gap)
        cost = np.where(gap >= 0, cost, np.inf)
        low = float(cost.min())
        if low > best + _COST_TOL:
            continue
        ok = cost <= low + _COST_TOL
        # Prefer the longest swing (early lift-off, late touch-down).
        score = np.where(ok, gap, -1)
        flat = int(np.argmax(score))
        r, c = divmod(flat, k)
        if low < best - _COST_TOL or int(score.flat[flat]) > best_gap:
            best, best_gap, best_l, best_d = min(best, low), int(score.flat[flat]), c, d0 + r
    return float(best), best_l, best_d


def _evaluate(problem: _Problem, durations: np.ndarray, dt: float) -> DurationEvaluation:
    problem.evaluations += 1
    traj = Trajectory(
        problem.V, problem.xi_f, problem.x_s, durations, problem.robot.b, problem.interpolation
    )
    starts = traj.phase_start_times
    local = [_phase_samples(float(T), dt) for T in durations]
    offsets = np.concatenate(([0], np.cumsum([t.size for t in local])))
    times = np.concatenate([starts[i] + t for i, t in enumerate(local)])
    times = np.minimum(times, traj.duration)
    sample = traj.sample(times)
    wrench = com_wrench(sample.com, sample.vrp, problem.robot)

    # Group the feasibility requests by stance so each stance is one batch call.
    requests: dict[bytes, tuple[Stance, list[tuple[int, str]]]] = {}
    for spec in problem.phases:
        roles = [("before", spec.before)]
        if spec.swing is not None:
            roles += [("swing", spec.swing), ("after", spec.after)]
        for role, stance in roles:
            requests.setdefault(stance.key, (stance, []))[1].append((spec.index, role))
    masks: list[dict[str, np.ndarray]] = [{} for _ in problem.phases]
    for stance, uses in requests.values():
        rows = np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i, _ in uses])
        feasible = np.asarray(
            problem.checker.feasible_batch(sample.com[rows], stance, wrench[rows]), dtype=bool
        )
        pos = 0
        for i, role in uses:
            size = offsets[i + 1] - offsets[i]
            masks[i][role] = feasible[pos : pos + size]
            pos += size

    results: list[_PhaseResult] = []
    for spec, t_loc in zip(problem.phases, local, strict=True):
        step = float(t_loc[1] - t_loc[0])
        m = masks[spec.index]
        if spec.swing is None:
            bad = int(np.count_nonzero(~m["before"]))
            lift = touch = None
        else:
            margin = max(1, int(math.ceil(problem.switch_margin / step - 1e-9)))
            earliest = 0
            if spec.free_make:  # a limb free since t = 0 needs min_swing_time to get there
                wait = problem.min_swing_time - float(starts[spec.index])
                earliest = max(0, int(math.ceil(wait / step - 1e-9)))
            bad_f, lift, touch = _choose_switch(
                spec, m, step, margin, problem.min_swing_time, earliest
            )
            bad = bad_f
        failure = ""
        if bad > 0:
            failure = _describe_phase(problem, spec, m, t_loc, starts[spec.index], lift, touch)
        results.append(_PhaseResult(t_loc, step, m, bad * step, lift, touch, failure))

    lift_off = tuple(
        None if r.lift_index is None else float(starts[i] + r.times[r.lift_index])
        for i, r in enumerate(results)
    )
    touch_down = tuple(
        None if r.touch_index is None else float(starts[i] + r.times[r.touch_index])
        for i, r in enumerate(results)
    )
    deficits = []
    failures = [r.failure for r in results if r.failure]
    for s in problem.swings:
        if s.touch_phase is None:
            continue
        # a limb in the air from the start of the motion swings from t = 0
        start = 0.0 if s.lift_phase is None else lift_off[s.lift_phase]
        swing = touch_down[s.touch_phase] - start
        deficit = max(0.0, problem.min_swing_time - swing)
        deficits.append(deficit)
        if deficit > 1e-9:
            failures.append(
                f"swing {_label(problem, s.broken_contact)} -> {_label(problem, s.made_contact)}"
                f" (phases {s.lift_phase or 0}-{s.touch_phase}) lasts {swing:.3f} s < "
                f"min_swing_time {problem.min_swing_time:g} s"
            )
    phase_violation = np.array([r.violation for r in results])
    deficit_arr = np.array(deficits, dtype=float)
    violation = float(phase_violation.sum() + deficit_arr.sum())
    return DurationEvaluation(
        durations=np.array(durations, dtype=float),
        feasible=violation <= 1e-12,
        violation=violation,
        phase_violation=phase_violation,
        swing_deficit=deficit_arr,
        lift_off=lift_off,
        touch_down=touch_down,
        failures=tuple(failures),
        trajectory=traj,
        check_dt=float(max(r.step for r in results)),
    )


def _label(problem: _Problem, contact: int | None) -> str:
    if contact is None:
        return "air"
    return contact_label(problem.contacts[contact], contact)


def _describe_phase(problem, spec, masks, t_loc, start, lift, touch) -> str:
    """One line on what fails in a phase (which stance, when)."""
    stances = problem.scenario.stances
    parts = []
    k = t_loc.size
    if spec.swing is None:
        regions = [("stance", spec.before, masks["before"], 0, k)]
    else:
        lo = 0 if lift is None else lift
        hi = k if touch is None else touch
        if lift is None:
            lo = hi
        regions = [
            ("before lift-off", spec.before, masks["before"], 0, lo),
            ("swing support", spec.swing, masks["swing"], lo, hi),
            ("after touch-down", spec.after, masks["after"], hi, k),
        ]
    for what, stance, mask, lo, hi in regions:
        bad = np.flatnonzero(~mask[lo:hi]) + lo
        if bad.size:
            names = ",".join(contact_label(c) for c in stance.contacts)
            parts.append(
                f"{what} [{names}] infeasible at {bad.size} samples, "
                f"t = {start + t_loc[bad[0]]:.3f}..{start + t_loc[bad[-1]]:.3f} s"
            )
    if not parts:
        parts.append("switch margins cannot be met")
    a = stances[spec.from_stance]
    return (
        f"phase {spec.index} (stance {spec.from_stance} -> {spec.to_stance}, "
        f"{len(a)} contacts): " + "; ".join(parts)
    )


def evaluate_durations(
    V,
    scenario,
    durations,
    *,
    xi_f=None,
    x_s=None,
    dt: float = MAX_SAMPLE_STEP,
    min_swing_time: float = 0.4,
    switch_margin: float = 0.02,
    feasibility: WrenchFeasibility | None = None,
) -> DurationEvaluation:
    """Check one duration vector: feasibility of every sample with the best stance switches.

    Uses the batch feasibility path (``WrenchFeasibility.feasible_batch``) on the CoM trajectory
    sampled every ``dt`` or less in each phase, the wrench ``[m (x - v)/b² - m g; 0]`` of each
    sample (NOTES.md) and the stance model described in :func:`plan_durations`.

    Args:
        V: VRP waypoints (n, 3) in m, n = ``len(scenario.waypoint_stances)``.
        scenario: a :class:`~dcm_gym.scenarios.Scenario`.
        durations: phase durations (n - 1,) in s, each > 0 (the scenario's bounds are not
            enforced here).
        xi_f: DCM target ξ_f (3,) in m; default ``V[-1]``.
        x_s: CoM start x_s (3,) in m; default ``V[0]``.
        dt: largest sampling step in s, in (0, 0.01].
        min_swing_time: least time in s between lift-off and touch-down of a re-made contact.
        switch_margin: time in s by which each stance must stay feasible beyond its switch
            (at least one sample).
        feasibility: the :class:`~dcm_gym.contacts.WrenchFeasibility` to use (default: a new
            one for ``scenario.robot``).

    Returns:
        A :class:`DurationEvaluation`.

    Raises:
        ShapeError, NonFiniteError, OutOfRangeError, ScenarioError: invalid arguments.
        InfeasibleError: two consecutive stances share no contact.
    """
    dt = _check_dt(dt)
    problem = _make_problem(
        V, scenario, xi_f, x_s, None, None, min_swing_time, switch_margin, feasibility
    )
    tau = _check_durations(durations, len(problem.phases))
    return _evaluate(problem, tau, dt)


def _check_dt(dt) -> float:
    dt = positive_scalar("dt", dt)
    if dt > MAX_SAMPLE_STEP + 1e-15:
        raise OutOfRangeError(
            f"dt: the trajectory must be sampled at least every {MAX_SAMPLE_STEP} s, got {dt} s"
        )
    return dt


def _check_durations(durations, n_phases: int) -> np.ndarray:
    tau = as_float_array("durations", durations, (n_phases,))
    if np.any(tau <= 0.0):
        raise OutOfRangeError("durations: every phase duration must be > 0 s")
    return tau.copy()


# ----------------------------------------------------------------------------------------------
# Search
# ----------------------------------------------------------------------------------------------


def _candidates(current: float, t_min: float, t_max: float, grid_size: int) -> np.ndarray:
    grid = np.geomspace(t_min, t_max, grid_size) if t_max > t_min else np.array([t_min])
    local = current * np.array([0.5, 0.7, 0.85, 1.2, 1.4, 2.0])
    values = np.unique(np.clip(np.concatenate((grid, local)), t_min, t_max))
    return values[np.abs(np.log(values / current)) > 1e-9]


def _sweep_order(ev: DurationEvaluation) -> list[int]:
    n = ev.phase_violation.size
    return sorted(range(n), key=lambda i: (-ev.phase_violation[i], i))


def plan_durations(
    V,
    scenario,
    *,
    xi_f=None,
    x_s=None,
    dt: float = MAX_SAMPLE_STEP,
    min_swing_time: float = 0.4,
    switch_margin: float = 0.02,
    initial_duration: float = 0.8,
    t_min: float | None = None,
    t_max: float | None = None,
    shorten: bool = True,
    shortest_duration: float = 0.3,
    duration_safety: float = 1.15,
    max_sweeps: int = 6,
    grid_size: int = 10,
    check_refinement: int = 4,
    feasibility: WrenchFeasibility | None = None,
    restart_durations: tuple[float, ...] = (1.2, 0.5, 1.6),
) -> DurationPlan:
    """Find phase durations and stance switch times for a feasible motion (reference [16]).

    Phase i runs from waypoint i to i + 1; waypoint i belongs to stance
    ``scenario.waypoint_stances[i]``. Where consecutive waypoints have different stances A, B,
    the broken contacts ``A - B`` leave at a lift-off time and the made contacts ``B - A``
    touch down at a later time inside phase i; in between, the active stance is ``A ∩ B``
    (which must be non-empty). A broken contact that is re-made (paired by kind: an identical
    contact first, else first broken first re-made) stays in the air at least
    ``min_swing_time``; a contact made by a limb that is free from the start (made, never
    broken before) touches down no earlier than ``min_swing_time`` after the start. Every
    stance should stay feasible ``switch_margin`` beyond its switches.

    Search: start from ``initial_duration`` for every phase and evaluate the whole trajectory
    (Section III, sampled every ``dt`` or less, batch feasibility path); while infeasible, sweep
    over the phases (worst first) and replace each duration by the best of a bracket of
    candidates in ``[t_min, t_max]`` (log grid plus local steps), re-validating the complete
    trajectory for every candidate since one duration moves all CoM waypoints (eq. (30)). Once
    feasible, and with ``shorten``, each duration is bisected down to the shortest feasible
    value (the binary search of [16]), kept ``duration_safety`` times above it. The result is
    re-checked with samples ``check_refinement`` times denser; a failure there restarts the
    search at that density. The coordinate search is local: when it ends infeasible, it is
    restarted from each of ``restart_durations`` for every phase before giving up.

    Args:
        V: VRP waypoints v_1..v_n (n, 3) in m, world frame, n = ``scenario.n_waypoints``.
        scenario: a :class:`~dcm_gym.scenarios.Scenario` (stances, waypoint_stances, robot,
            interpolation, t_min, t_max).
        xi_f: DCM target point ξ_f (3,) in m; default ``V[-1]`` (Section V).
        x_s: CoM start point x_s (3,) in m; default ``V[0]`` (Section V).
        dt: largest sampling step of the search's feasibility checks, in s, in (0, 0.01].
        min_swing_time: least time in s between lift-off and touch-down of a contact that is
            broken and re-made.
        switch_margin: time in s for which each stance should remain feasible past its switch
            (robustness of the switch times to the sampling and to tracking errors; never less
            than one sample); when no plan exists with it, the search is repeated with the
            one-sample minimum (``plan.switch_margin`` is then 0).
        initial_duration: first guess of every phase duration, in s (clipped to the bounds).
        t_min: shortest phase duration in s; default ``scenario.t_min``.
        t_max: longest phase duration in s; default ``scenario.t_max``.
        shorten: bisect each duration down towards the shortest feasible one.
        shortest_duration: floor in s of the shortening (never below ``t_min``); the default
            0.3 s keeps weight shifts trackable by a whole-body controller, ``t_min`` gives
            the fastest plan.
        duration_safety: factor >= 1 kept above the shortest feasible duration when shortening.
        max_sweeps: most coordinate sweeps over the phases while infeasible.
        grid_size: number of log-spaced candidates per phase in a sweep.
        check_refinement: the final check samples every ``dt / check_refinement`` (int >= 1).
        feasibility: :class:`~dcm_gym.contacts.WrenchFeasibility` to use (default: a new one for
            ``scenario.robot``).
        restart_durations: further first guesses (s, each phase alike, clipped to the bounds)
            tried in order when the search from ``initial_duration`` fails; ``()`` disables
            the restarts.

    Returns:
        A :class:`~dcm_gym.planning.durations_plan.DurationPlan`.

    Raises:
        ShapeError, NonFiniteError, OutOfRangeError, InvalidArgumentError, ScenarioError:
            invalid arguments (each message names the argument).
        InfeasibleError: no durations within the bounds give a feasible motion; the message
            lists, per failing phase, the stance, the time span and whether kinematics or
            dynamics fail; ``error.report`` holds the same as a dict.
    """
    started = time.perf_counter()
    dt = _check_dt(dt)
    initial_duration = positive_scalar("initial_duration", initial_duration)
    duration_safety = finite_scalar("duration_safety", duration_safety)
    if duration_safety < 1.0:
        raise OutOfRangeError(f"duration_safety: must be >= 1, got {duration_safety}")
    max_sweeps = _check_int("max_sweeps", max_sweeps, 0)
    grid_size = _check_int("grid_size", grid_size, 2)
    check_refinement = _check_int("check_refinement", check_refinement, 1)
    if not isinstance(shorten, bool | np.bool_):
        raise InvalidArgumentError(f"shorten: expected a bool, got {type(shorten).__name__}")
    shortest_duration = positive_scalar("shortest_duration", shortest_duration)
    problem = _make_problem(
        V, scenario, xi_f, x_s, t_min, t_max, min_swing_time, switch_margin, feasibility
    )
    floor = min(max(shortest_duration, problem.t_min), problem.t_max)
    n_phases = len(problem.phases)
    if isinstance(restart_durations, str) or not hasattr(restart_durations, "__iter__"):
        raise InvalidArgumentError(
            f"restart_durations: expected a sequence of durations, got {restart_durations!r}"
        )
    guesses = [initial_duration]
    guesses += [positive_scalar("restart_durations", d) for d in restart_durations]
    first_guesses = [
        np.full(n_phases, float(np.clip(d, problem.t_min, problem.t_max))) for d in guesses
    ]

    sweeps = 0
    report = None  # the search from initial_duration under the last margin, as reported
    margins = (problem.switch_margin, 0.0) if problem.switch_margin > 0.0 else (0.0,)
    for margin in margins:
        problem.switch_margin = margin
        for k, first_guess in enumerate(first_guesses):
            step, tau0 = dt, first_guess
            for _attempt in range(3):
                result, n_sweeps = _search(problem, tau0, step, max_sweeps, grid_size)
                sweeps += n_sweeps
                last = (result, step)
                if not result.feasible:
                    break
                if shorten:
                    result = _shorten(problem, result, step, duration_safety, floor)
                fine = _evaluate(problem, result.durations, step / check_refinement)
                if fine.feasible:
                    return _make_plan(problem, fine, started, sweeps)
                last = (fine, step / check_refinement)
                tau0 = result.durations
                step = step / check_refinement
            if k == 0:
                report = last
    raise _infeasible(problem, *report)


def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidArgumentError(f"{name}: expected an int, got {type(value).__name__}")
    if value < minimum:
        raise OutOfRangeError(f"{name}: must be >= {minimum}, got {value}")
    return int(value)


def _search(
    problem: _Problem, tau0: np.ndarray, dt: float, max_sweeps: int, grid_size: int
) -> tuple[DurationEvaluation, int]:
    best = _evaluate(problem, tau0, dt)
    sweeps = 0
    while not best.feasible and sweeps < max_sweeps:
        sweeps += 1
        improved = False
        for i in _sweep_order(best):
            if best.feasible:
                break
            current = best.durations[i]
            for value in _candidates(current, problem.t_min, problem.t_max, grid_size):
                tau = best.durations.copy()
                tau[i] = value
                ev = _evaluate(problem, tau, dt)
                if ev.violation < best.violation - 1e-12:
                    best, improved = ev, True
                    if ev.feasible:
                        break
        if not improved:
            break
    return best, sweeps


def _shorten(
    problem: _Problem, ev: DurationEvaluation, dt: float, safety: float, floor: float
) -> DurationEvaluation:
    """Bisect every duration towards the shortest feasible one (>= floor), phase by phase."""
    best = ev
    for i in range(best.durations.size):
        hi = best.durations[i]
        lo = floor
        if hi <= lo * (1.0 + 1e-6):
            continue
        tau = best.durations.copy()
        tau[i] = lo
        trial = _evaluate(problem, tau, dt)
        if trial.feasible:
            shortest, shortest_ev = lo, trial
        else:
            shortest, shortest_ev = hi, best
            for _ in range(6):
                mid = math.sqrt(lo * hi)
                tau = best.durations.copy()
                tau[i] = mid
                trial = _evaluate(problem, tau, dt)
                if trial.feasible:
                    hi, shortest, shortest_ev = mid, mid, trial
                else:
                    lo = mid
                if hi / lo < 1.05:
                    break
        target = min(best.durations[i], max(floor, shortest * safety))
        if target > shortest * (1.0 + 1e-9) and target < best.durations[i]:
            tau = best.durations.copy()
            tau[i] = target
            trial = _evaluate(problem, tau, dt)
            best = trial if trial.feasible else shortest_ev
        else:
            best = shortest_ev
    return best


def _make_plan(
    problem: _Problem, ev: DurationEvaluation, started: float, sweeps: int
) -> DurationPlan:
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
                broken=tuple(_label(problem, c) for c in spec.broken),
                made=tuple(_label(problem, c) for c in spec.made),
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
                from_contact=None
                if s.broken_contact is None
                else _label(problem, s.broken_contact),
                to_contact=None if s.made_contact is None else _label(problem, s.made_contact),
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
        switch_margin=problem.switch_margin,
        min_swing_time=problem.min_swing_time,
    )


def _infeasible(problem: _Problem, ev: DurationEvaluation, dt: float) -> InfeasibleError:
    kinds = _failure_kinds(problem, ev)
    lines = [
        f"no phase durations in [{problem.t_min:g}, {problem.t_max:g}] s give a feasible motion "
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


def _failure_kinds(problem: _Problem, ev: DurationEvaluation) -> list[str]:
    """Tell kinematic from dynamic failures at the failing phases' waypoint-stance samples."""
    out = []
    traj = ev.trajectory
    starts = traj.phase_start_times
    checker = problem.checker
    for spec in problem.phases:
        if ev.phase_violation[spec.index] <= 0.0:
            continue
        t = starts[spec.index] + _phase_samples(float(ev.durations[spec.index]), MAX_SAMPLE_STEP)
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
