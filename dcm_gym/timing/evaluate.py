"""Evaluation of one duration vector: the sampled trajectory and the best stance switches.

For phase durations ``τ`` (Section IV) the CoM trajectory of Section III (waypoints of eq. (30))
is sampled at least every ``dt`` s per phase; each sample's wrench ``w = [m (x - v)/b² - m g; 0]``
is checked, ``FEASIBLE(x, σ, w)`` of Section V, against every stance the phase model of
:mod:`dcm_gym.timing.phases` may make active there (one batch call per stance), and
:func:`choose_switch` picks the lift-off / touch-down samples with the fewest infeasible ones.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.contacts import Stance, WrenchFeasibility, com_wrench
from dcm_gym.dcm import Trajectory
from dcm_gym.dcm.interpolation import as_interpolation
from dcm_gym.dcm.phase import coefficient_arrays
from dcm_gym.errors import BudgetExhaustedError, OutOfRangeError
from dcm_gym.timing.phases import PhaseSpec, Problem, label, make_problem
from dcm_gym.timing.plan import contact_label
from dcm_gym.timing.settings import EVALUATION_OPTIONS, TimingSettings, resolve_settings

__all__ = [
    "DurationEvaluation",
    "choose_switch",
    "evaluate_durations",
    "evaluate_problem",
    "phase_samples",
]

_COST_TOL = 1e-12

#: Most evaluations whose feasibility masks a problem keeps (:attr:`Problem.masks_cache`).
MASKS_CACHE_SIZE = 20000


@dataclass
class _PhaseResult:
    times: np.ndarray  # local sample times (k,)
    step: float
    masks: dict[str, np.ndarray]  # "before", "swing", "after" -> bool (k,)
    violation: float  # seconds of infeasible samples (after the best switch choice)
    lift_index: int | None
    touch_index: int | None
    failing: bool  # some sample infeasible (described by DurationEvaluation.failures)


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
        failures: human-readable description of each failing phase or swing (written when
            first read: a search reads them only for the evaluation it reports).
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
    describe: Callable[[], tuple[str, ...]] = field(repr=False, compare=False)
    trajectory: Trajectory = field(repr=False)
    check_dt: float = 0.0

    @property
    def failures(self) -> tuple[str, ...]:
        """Human-readable description of each failing phase or swing."""
        cached = self.__dict__.get("_failures")
        if cached is None:
            cached = tuple(self.describe())
            object.__setattr__(self, "_failures", cached)
        return cached


def phase_samples(T: float, dt: float) -> np.ndarray:
    """Local sample times of a phase of duration ``T``: at least 2, at most ``dt`` apart."""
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


def choose_switch(
    spec: PhaseSpec,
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
    bad_b = np.concatenate(([0], np.cumsum(~masks["after"])))
    k = masks["before"].size
    j = np.arange(k)
    if not spec.broken or not spec.made:
        # A on [0, j + margin), B on [j - margin, k): infeasible samples of both windows
        # (clipped to the phase; B's window is never empty, A's only at j = margin = 0)
        cost = bad_a[np.minimum(j + margin, k)] + (bad_b[k] - bad_b[np.maximum(j - margin, 0)])
    if not spec.broken:  # only made contacts: A (= swing support) until touch-down, then B
        best = cost.min()
        ok = cost <= best + _COST_TOL
        late = ok & (j >= earliest_touch)
        if spec.pair_earlier or not late.any():
            d = int(np.flatnonzero(ok)[-1])
        else:
            d = _run_lengths_best(late)
        return float(best), None, d
    if not spec.made:  # only broken contacts: A until lift-off, then B (= swing support)
        best = cost.min()
        ok = cost <= best + _COST_TOL
        ll = int(np.flatnonzero(ok)[0]) if spec.pair_later else _run_lengths_best(ok)
        return float(best), ll, None
    # Both: A on [0, l + m), A ∩ B on [l - m, d + m), B on [d - m, k), l <= d. The count is
    # separable, P(l) + Q(d), plus the swing-time deficit (in samples) when a contact broken
    # here is re-made here; minimise over l <= d in chunks of d to bound memory.
    bad_i = np.concatenate(([0], np.cumsum(~masks["swing"])))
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


def evaluate_problem(problem: Problem, durations: np.ndarray, dt: float) -> DurationEvaluation:
    """Evaluate ``durations`` on ``problem`` at sampling step ``dt`` (counts an evaluation).

    Raises:
        BudgetExhaustedError: the problem's deadline has passed or its evaluation budget is
            spent (the search turns it into the error that says what was tried).
    """
    return evaluate_problem_many(problem, [durations], dt)[0]


def evaluate_problem_many(problem: Problem, candidates, dt: float) -> list[DurationEvaluation]:
    """Evaluate several duration vectors at once (each counts an evaluation).

    The same result per vector as :func:`evaluate_problem`; the feasibility checks of all of
    them go to one batch call per stance (the duration search's candidates for one phase).
    Within the budget, only the leading candidates that fit are evaluated (the list returned
    may be shorter than ``candidates``; the next call raises): as many as the evaluations
    left, and as many as the time left holds at the rate of the problem's last batch, so
    that the search ends before its deadline, not one batch after it.

    Raises:
        BudgetExhaustedError: the problem's deadline has passed (or is nearer than one
            evaluation) or its evaluation budget is spent, before the first candidate.
    """
    candidates = list(candidates)
    if problem.max_evaluations is not None:
        left = problem.max_evaluations - problem.evaluations
        if left <= 0:
            raise BudgetExhaustedError(f"{problem.evaluations} evaluations")
        candidates = candidates[:left]
    started = time.perf_counter()
    if problem.deadline is not None:
        fits = (problem.deadline - started) / max(problem.seconds_per_evaluation, 1e-9)
        if fits < 1.0:
            raise BudgetExhaustedError(f"{problem.settings.time_budget:g} s")
        candidates = candidates[: int(fits)]
    problem.evaluations += len(candidates)
    cache = problem.masks_cache
    keys = [(float(dt), np.asarray(durations, dtype=float).tobytes()) for durations in candidates]
    known = {key: cache[key] for key in keys if key in cache}
    fresh = list(dict.fromkeys(key for key in keys if key not in known))
    if fresh:
        first = {key: k for k, key in reversed(list(enumerate(keys)))}
        computed = _masks_of(problem, [candidates[first[key]] for key in fresh], dt)
        known.update(zip(fresh, computed, strict=True))
        while cache and len(cache) + len(fresh) > MASKS_CACHE_SIZE:
            del cache[next(iter(cache))]  # the oldest first
        cache.update((key, known[key]) for key in fresh)
    results = [
        _assemble(problem, durations, *known[key])
        for durations, key in zip(candidates, keys, strict=True)
    ]
    if fresh:  # the rate of the evaluations that sampled (a cache hit only assembles)
        problem.seconds_per_evaluation = (time.perf_counter() - started) / len(fresh)
    return results


def _masks_of(problem: Problem, candidates, dt: float) -> list[tuple]:
    """Sample each duration vector and check its samples: ``(trajectory, local, masks)``.

    The feasibility checks of all candidates go to one batch call per stance.
    """
    sampled = [_sample(problem, durations, dt) for durations in candidates]
    # Group the feasibility requests by stance so each stance is one batch call.
    requests: dict[bytes, tuple[Stance, list[tuple[int, str]]]] = {}
    for spec in problem.phases:
        roles = [("before", spec.before)]
        if spec.swing is not None:
            roles += [("swing", spec.swing), ("after", spec.after)]
        for role, stance in roles:
            requests.setdefault(stance.key, (stance, []))[1].append((spec.index, role))
    masks = [[{} for _ in problem.phases] for _ in candidates]
    for stance, uses in requests.values():
        rows = [
            np.concatenate([np.arange(one.offsets[i], one.offsets[i + 1]) for i, _ in uses])
            for one in sampled
        ]
        com = np.concatenate([one.com[r] for one, r in zip(sampled, rows, strict=True)])
        wrench = np.concatenate([one.wrench[r] for one, r in zip(sampled, rows, strict=True)])
        feasible = np.asarray(problem.checker.feasible_batch(com, stance, wrench), dtype=bool)
        pos = 0
        for k, one in enumerate(sampled):
            for i, role in uses:
                size = one.offsets[i + 1] - one.offsets[i]
                masks[k][i][role] = feasible[pos : pos + size]
                pos += size
    return [(one.trajectory, one.local, masks[k]) for k, one in enumerate(sampled)]


class _Samples(NamedTuple):
    """The sampled trajectory of one duration vector."""

    trajectory: Trajectory
    local: list[np.ndarray]  # local sample times per phase
    offsets: np.ndarray  # first sample of each phase in com / wrench, (phases + 1,)
    com: np.ndarray  # CoM at every sample (k, 3)
    wrench: np.ndarray  # wrench at every sample (k, 6)


def _sample(problem: Problem, durations, dt: float) -> _Samples:
    """Sample the trajectory of ``durations``: the CoM and wrench at every sample.

    Phase i's samples are its local times ``t`` (:func:`phase_samples`), at ``u = t / T_i``:
    the VRP of eq. (12) and the CoM of eq. (17) from the phase's waypoints, the coefficients
    of each phase duration computed once per problem (:attr:`Problem.phase_cache`).
    """
    traj = Trajectory(
        problem.V, problem.xi_f, problem.x_s, durations, problem.robot.b, problem.interpolation
    )
    parts = [_phase_part(problem, float(T), dt) for T in durations]
    local = [part[0] for part in parts]
    counts = [t.size for t in local]
    offsets = np.concatenate(([0], np.cumsum(counts)))
    phase = np.repeat(np.arange(len(parts)), counts)
    coefficients = np.concatenate([part[1] for part in parts], axis=1)
    share = np.concatenate([part[2] for part in parts])[:, None]
    v0, v_t = traj.V[phase], traj.V[phase + 1]
    vrp = (1.0 - share) * v0 + share * v_t
    com = (
        coefficients[0][:, None] * v0
        + coefficients[1][:, None] * v_t
        + coefficients[2][:, None] * traj.dcm_waypoints[phase + 1]
        + coefficients[3][:, None] * traj.com_waypoints[phase]
    )
    wrench = com_wrench(com, vrp, problem.robot)
    return _Samples(traj, local, offsets, com, wrench)


#: Most phase durations whose coefficients a problem keeps (:attr:`Problem.phase_cache`).
PHASE_CACHE_SIZE = 4096


def _phase_part(problem: Problem, T: float, dt: float) -> tuple:
    """Local times, CoM coefficients (4, k) of eq. (17) and VRP shares of eq. (12) of a phase."""
    key = (T, float(dt))
    part = problem.phase_cache.get(key)
    if part is None:
        t = phase_samples(T, dt)
        u = np.clip(t / T, 0.0, 1.0)
        interpolation = as_interpolation(problem.interpolation)
        _, com = coefficient_arrays(u, np.full(u.shape, T / problem.robot.b), interpolation)
        part = (t, com, interpolation(u))
        cache = problem.phase_cache
        if len(cache) >= PHASE_CACHE_SIZE:
            del cache[next(iter(cache))]  # the oldest first
        cache[key] = part
    return part


def _assemble(problem: Problem, durations, traj, local, masks) -> DurationEvaluation:
    """The evaluation of one duration vector from its per-phase feasibility masks."""
    starts = traj.phase_start_times
    results: list[_PhaseResult] = []
    failing_phases: list[tuple] = []
    for spec, t_loc in zip(problem.phases, local, strict=True):
        step = float(t_loc[1] - t_loc[0])
        m = masks[spec.index]
        if spec.swing is None:
            bad = int(np.count_nonzero(~m["before"]))
            lift = touch = None
        else:
            margin = max(1, int(math.ceil(problem.settings.switch_margin / step - 1e-9)))
            earliest = 0
            if spec.free_make:  # a limb free since t = 0 needs min_swing_time to get there
                wait = problem.settings.min_swing_time - float(starts[spec.index])
                earliest = max(0, int(math.ceil(wait / step - 1e-9)))
            bad_f, lift, touch = choose_switch(
                spec, m, step, margin, problem.settings.min_swing_time, earliest
            )
            bad = bad_f
        failing = bad > 0
        if failing:  # described only when read (DurationEvaluation.failures)
            failing_phases.append((spec, m, t_loc, starts[spec.index], lift, touch))
        results.append(_PhaseResult(t_loc, step, m, bad * step, lift, touch, failing))

    lift_off = tuple(
        None if r.lift_index is None else float(starts[i] + r.times[r.lift_index])
        for i, r in enumerate(results)
    )
    touch_down = tuple(
        None if r.touch_index is None else float(starts[i] + r.times[r.touch_index])
        for i, r in enumerate(results)
    )
    deficits = []
    swing_failures = []
    for s in problem.swings:
        if s.touch_phase is None:
            continue
        # a limb in the air from the start of the motion swings from t = 0
        start = 0.0 if s.lift_phase is None else lift_off[s.lift_phase]
        swing = touch_down[s.touch_phase] - start
        deficit = max(0.0, problem.settings.min_swing_time - swing)
        deficits.append(deficit)
        if deficit > 1e-9:
            swing_failures.append(
                f"swing {label(problem, s.broken_contact)} -> {label(problem, s.made_contact)}"
                f" (phases {s.lift_phase or 0}-{s.touch_phase}) lasts {swing:.3f} s < "
                f"min_swing_time {problem.settings.min_swing_time:g} s"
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
        describe=lambda: tuple(
            [_describe_phase(problem, *phase) for phase in failing_phases] + swing_failures
        ),
        trajectory=traj,
        check_dt=float(max(r.step for r in results)),
    )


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
    feasibility: WrenchFeasibility | None = None,
    settings: TimingSettings | None = None,
    **options,
) -> DurationEvaluation:
    """Check one duration vector: feasibility of every sample with the best stance switches.

    Uses the batch feasibility path (``WrenchFeasibility.feasible_batch``) on the CoM trajectory
    sampled every ``dt`` or less in each phase, the wrench ``[m (x - v)/b² - m g; 0]`` of each
    sample (NOTES.md) and the stance model described in :func:`~dcm_gym.timing.plan_durations`.

    Args:
        V: VRP waypoints (n, 3) in m, n = ``len(scenario.waypoint_stances)``.
        scenario: a :class:`~dcm_gym.scenarios.Scenario`.
        durations: phase durations (n - 1,) in s, each > 0 (the scenario's bounds are not
            enforced here).
        xi_f: DCM target ξ_f (3,) in m; default ``V[-1]``.
        x_s: CoM start x_s (3,) in m; default ``V[0]``.
        feasibility: the :class:`~dcm_gym.contacts.WrenchFeasibility` to use (default: a new
            one for ``scenario.robot``).
        settings: a :class:`~dcm_gym.timing.TimingSettings`; its ``dt``, ``min_swing_time`` and
            ``switch_margin`` are used (default: ``TimingSettings()``).
        **options: ``dt`` (largest sampling step in s, in (0, 0.01]), ``min_swing_time`` (least
            time in s between lift-off and touch-down of a re-made contact) and
            ``switch_margin`` (time in s by which each stance must stay feasible beyond its
            switch, at least one sample), overriding ``settings``.

    Returns:
        A :class:`DurationEvaluation`.

    Raises:
        ShapeError, NonFiniteError, OutOfRangeError, ScenarioError: invalid arguments.
        TypeError: an unknown option.
        InfeasibleError: two consecutive stances share no contact.
    """
    settings = resolve_settings("evaluate_durations", settings, options, EVALUATION_OPTIONS)
    problem = make_problem(V, scenario, settings, xi_f=xi_f, x_s=x_s, feasibility=feasibility)
    tau = _check_durations(durations, len(problem.phases))
    return evaluate_problem(problem, tau, problem.settings.dt)


def _check_durations(durations, n_phases: int) -> np.ndarray:
    tau = as_float_array("durations", durations, (n_phases,))
    if np.any(tau <= 0.0):
        raise OutOfRangeError("durations: every phase duration must be > 0 s")
    return tau.copy()
