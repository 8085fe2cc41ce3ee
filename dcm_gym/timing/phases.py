"""Phase model of the duration planner: stances per phase, swing supports and swing pairs.

Phase i runs from VRP waypoint i (stance A) to waypoint i + 1 (stance B), with duration T_i of
Section IV's ``τ``. Stance model: ``A`` on ``[0, lift_off)``, the swing support ``A ∩ B`` on
``[lift_off, touch_down)`` and ``B`` on ``[touch_down, T_i]``. The contacts of ``A - B`` are
broken at lift-off, those of ``B - A`` made at touch-down. A contact that is broken and later
re-made (paired by kind, an identical contact first, otherwise first broken first re-made) must
stay in the air at least ``min_swing_time``, and a limb free from the start touches down no
earlier than that. :class:`Problem` bundles this model with the waypoints, the feasibility
checker of Section V and the :class:`~dcm_gym.timing.settings.TimingSettings` (internal).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dcm_gym._validation import as_point, as_points
from dcm_gym.contacts import Contact, Stance, WrenchFeasibility
from dcm_gym.contacts.scenario_shape import validate_scenario
from dcm_gym.errors import InfeasibleError, InvalidArgumentError, ShapeError
from dcm_gym.timing.plan import contact_label
from dcm_gym.timing.settings import TimingSettings

__all__ = ["PhaseSpec", "Problem", "SwingPair", "build_phases", "label", "make_problem"]


@dataclass(frozen=True)
class PhaseSpec:
    """Static description of phase i (independent of the durations)."""

    index: int
    from_stance: int
    to_stance: int
    before: Stance
    swing: Stance | None  # None for a steady phase (same contacts at both ends)
    after: Stance
    broken: tuple[int, ...]  # indices into Problem.contacts
    made: tuple[int, ...]
    pair_later: bool  # a contact broken here is re-made in a later phase
    pair_earlier: bool  # a contact made here was broken in an earlier phase
    pair_within: bool  # a contact broken here is re-made in this phase
    free_make: bool = False  # a contact made here by a limb in the air since the start


@dataclass(frozen=True)
class SwingPair:
    """A broken contact and the contact it is re-made at (``None`` for an open end)."""

    broken_contact: int | None
    made_contact: int | None
    lift_phase: int | None
    touch_phase: int | None


@dataclass
class Problem:
    """One planning problem: waypoints, phase model, checker and settings (mutable counters).

    ``settings`` has its duration bounds set (:meth:`TimingSettings.bounded`); the search
    replaces it to relax the switch margin, and ``evaluations`` counts full-trajectory checks.
    ``deadline`` (a :func:`time.perf_counter` value, or ``None``) and ``max_evaluations`` bound
    the search (:attr:`TimingSettings.time_budget`, :attr:`TimingSettings.max_evaluations`);
    ``tried`` lists the searches run so far, for the error when the budget runs out;
    ``masks_cache`` keeps the feasibility masks of the evaluations so far (evaluate.py).
    """

    V: np.ndarray
    xi_f: np.ndarray
    x_s: np.ndarray
    scenario: object
    robot: object
    interpolation: object
    checker: WrenchFeasibility
    settings: TimingSettings
    contacts: list[Contact]
    phases: list[PhaseSpec]
    swings: list[SwingPair]
    evaluations: int = 0
    deadline: float | None = None
    seconds_per_evaluation: float = 0.0  # of the last batch evaluated (evaluate.py)
    max_evaluations: int | None = None
    tried: list[str] = field(default_factory=list)
    # (dt, durations) -> (trajectory, local sample times, masks) of earlier evaluations: the
    # masks do not depend on the switch margin, so a search repeated at another margin (or
    # a restart that comes back to a point) re-assembles them instead of re-sampling
    masks_cache: dict = field(default_factory=dict, repr=False)
    # (T, dt) -> (local sample times, CoM coefficients (4, k), VRP shares (k,)) of one phase:
    # a coordinate search's candidates differ in one duration, so the others' closed-form
    # coefficients (eqs. (12), (17)) are reused (evaluate.py)
    phase_cache: dict = field(default_factory=dict, repr=False)


def _stance_keys(stance: Stance) -> list[bytes]:
    return [c.key for c in stance.contacts]


def build_phases(scenario) -> tuple[list[Contact], list[PhaseSpec], list[SwingPair]]:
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
    swings: list[SwingPair] = []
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
                swings.append(SwingPair(None, c, None, i))
            else:
                bc, bp = open_breaks.pop(match)
                swings.append(SwingPair(bc, c, bp, i))
    for bc, bp in open_breaks:
        swings.append(SwingPair(bc, None, bp, None))

    phases = []
    for i, a, b, sa, sb, broken, made in raw:
        if not broken and not made:
            phases.append(PhaseSpec(i, a, b, sa, None, sb, (), (), False, False, False))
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
            PhaseSpec(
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


def make_problem(
    V, scenario, settings: TimingSettings, *, xi_f=None, x_s=None, feasibility=None
) -> Problem:
    """Check the arguments and build the :class:`Problem` of ``V`` on ``scenario``.

    Args:
        V: VRP waypoints (n, 3) in m, n = ``len(scenario.waypoint_stances)``.
        scenario: a :class:`~dcm_gym.scenarios.Scenario`.
        settings: the planner settings (bounds ``None`` taken from the scenario).
        xi_f: DCM target ξ_f (3,) in m; default ``V[-1]``.
        x_s: CoM start x_s (3,) in m; default ``V[0]``.
        feasibility: a :class:`~dcm_gym.contacts.WrenchFeasibility` (default: a new one for
            ``scenario.robot``).

    Raises:
        ShapeError, NonFiniteError, OutOfRangeError, InvalidArgumentError, ScenarioError:
            invalid arguments.
        InfeasibleError: consecutive stances share no contact, or a contact broken and re-made
            inside one phase cannot swing long enough within ``t_max``.
    """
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
    settings = settings.bounded(scenario)
    if feasibility is None:
        feasibility = WrenchFeasibility(scenario.robot)
    elif not isinstance(feasibility, WrenchFeasibility):
        raise InvalidArgumentError(
            f"feasibility: expected a WrenchFeasibility, got {type(feasibility).__name__}"
        )
    contacts, phases, swings = build_phases(scenario)
    min_swing_time, switch_margin = settings.min_swing_time, settings.switch_margin
    for spec in phases:
        if spec.pair_within and min_swing_time + 2.0 * switch_margin > settings.t_max:
            raise InfeasibleError(
                f"phase {spec.index}: a contact is broken and re-made inside the phase, which "
                f"needs min_swing_time + 2 switch_margin = "
                f"{min_swing_time + 2 * switch_margin:g} s > t_max = {settings.t_max:g} s"
            )
    return Problem(
        V=V,
        xi_f=xi_f,
        x_s=x_s,
        scenario=scenario,
        robot=scenario.robot,
        interpolation=scenario.interpolation,
        checker=feasibility,
        settings=settings,
        contacts=contacts,
        phases=phases,
        swings=swings,
    )


def label(problem: Problem, contact: int | None) -> str:
    """Label of contact ``contact`` of the problem (``"air"`` for ``None``)."""
    if contact is None:
        return "air"
    return contact_label(problem.contacts[contact], contact)
