"""Settings of the duration planner: one frozen :class:`TimingSettings` for every entry point.

The phase-duration bounds ``[t_min, t_max]`` of Section IV (default: the scenario's), the
sampling step of the feasibility checks of Section V (at most :data:`MAX_SAMPLE_STEP`), the
swing and switch-time margins of the stance model (:mod:`dcm_gym.timing.phases`) and the knobs
of the coordinate search of reference [16] (:mod:`dcm_gym.timing.search`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import finite_scalar, positive_scalar
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError

__all__ = ["DEFAULT_TIME_BUDGET", "MAX_SAMPLE_STEP", "TimingSettings", "resolve_settings"]

#: Largest sampling step of the feasibility checks allowed by the planner, in s.
MAX_SAMPLE_STEP = 0.01

#: Default wall-time budget of one duration search (s): a placement gets an answer in bounded
#: time, durations or an :class:`~dcm_gym.errors.InfeasibleError` saying the budget ran out.
DEFAULT_TIME_BUDGET = 30.0

#: Share of a time budget the searches keep in reserve: they stop that much before the budget
#: ends, so that the work after their last batch of evaluations (the search's bookkeeping and
#: its error report, the rest of ``plan_for_rollout``) ends within the budget (30 s budgets
#: ran 20-70 ms past it with no reserve, none of it inside an evaluation batch).
BUDGET_RESERVE = 0.01

#: The options :func:`~dcm_gym.timing.evaluate_durations` takes as keywords.
EVALUATION_OPTIONS = ("dt", "min_swing_time", "switch_margin")


@dataclass(frozen=True)
class TimingSettings:
    """Settings of the duration planner (every field is checked on construction).

    Attributes:
        dt: largest sampling step of the search's feasibility checks, in s, in (0, 0.01].
        min_swing_time: least time in s between lift-off and touch-down of a contact that is
            broken and re-made.
        switch_margin: time in s for which each stance should remain feasible past its switch
            (robustness of the switch times to the sampling and to tracking errors; never less
            than one sample); when no plan exists with it, the search is repeated with the
            one-sample minimum (``plan.switch_margin`` is then 0).
        initial_duration: first guess of every phase duration, in s (clipped to the bounds).
        t_min: shortest phase duration in s; ``None``: ``scenario.t_min``.
        t_max: longest phase duration in s; ``None``: ``scenario.t_max``.
        shorten: bisect each duration down towards the shortest feasible one.
        shortest_duration: floor in s of the shortening (never below ``t_min``); the default
            0.3 s keeps weight shifts trackable by a whole-body controller, ``t_min`` gives
            the fastest plan.
        duration_safety: factor >= 1 kept above the shortest feasible duration when shortening.
        max_sweeps: most coordinate sweeps over the phases while infeasible.
        grid_size: number of log-spaced candidates per phase in a sweep.
        check_refinement: the final check samples every ``dt / check_refinement`` (int >= 1).
        restart_durations: further first guesses (s, each phase alike, clipped to the bounds)
            tried in order when the search from ``initial_duration`` fails; ``()`` disables
            the restarts.
        time_budget: most wall seconds of one search (> 0; ``None``: unbounded). When it runs
            out, the search raises :class:`~dcm_gym.errors.InfeasibleError` saying so.
        max_evaluations: most full-trajectory evaluations of one search (int >= 1; ``None``:
            unbounded), likewise.

    Raises:
        ShapeError, NonFiniteError, OutOfRangeError, InvalidArgumentError: an invalid field
            (the message names it).
    """

    dt: float = MAX_SAMPLE_STEP
    min_swing_time: float = 0.4
    switch_margin: float = 0.02
    initial_duration: float = 0.8
    t_min: float | None = None
    t_max: float | None = None
    shorten: bool = True
    shortest_duration: float = 0.3
    duration_safety: float = 1.15
    max_sweeps: int = 6
    grid_size: int = 10
    check_refinement: int = 4
    restart_durations: tuple[float, ...] = (1.2, 0.5, 1.6)
    time_budget: float | None = DEFAULT_TIME_BUDGET
    max_evaluations: int | None = None

    def __post_init__(self) -> None:
        dt = positive_scalar("dt", self.dt)
        if dt > MAX_SAMPLE_STEP + 1e-15:
            raise OutOfRangeError(
                f"dt: the trajectory must be sampled at least every {MAX_SAMPLE_STEP} s, got {dt} s"
            )
        values = {"dt": dt}
        values["initial_duration"] = positive_scalar("initial_duration", self.initial_duration)
        duration_safety = finite_scalar("duration_safety", self.duration_safety)
        if duration_safety < 1.0:
            raise OutOfRangeError(f"duration_safety: must be >= 1, got {duration_safety}")
        values["duration_safety"] = duration_safety
        values["max_sweeps"] = _check_int("max_sweeps", self.max_sweeps, 0)
        values["grid_size"] = _check_int("grid_size", self.grid_size, 2)
        values["check_refinement"] = _check_int("check_refinement", self.check_refinement, 1)
        if self.time_budget is not None:
            values["time_budget"] = positive_scalar("time_budget", self.time_budget)
        if self.max_evaluations is not None:
            values["max_evaluations"] = _check_int("max_evaluations", self.max_evaluations, 1)
        if not isinstance(self.shorten, bool | np.bool_):
            raise InvalidArgumentError(
                f"shorten: expected a bool, got {type(self.shorten).__name__}"
            )
        values["shorten"] = bool(self.shorten)
        values["shortest_duration"] = positive_scalar("shortest_duration", self.shortest_duration)
        for name in ("t_min", "t_max"):
            value = getattr(self, name)
            values[name] = None if value is None else positive_scalar(name, value)
        if values["t_min"] is not None and values["t_max"] is not None:
            _check_bounds(values["t_min"], values["t_max"])
        values["min_swing_time"] = _non_negative("min_swing_time", self.min_swing_time)
        values["switch_margin"] = _non_negative("switch_margin", self.switch_margin)
        restarts = self.restart_durations
        if isinstance(restarts, str) or not hasattr(restarts, "__iter__"):
            raise InvalidArgumentError(
                f"restart_durations: expected a sequence of durations, got {restarts!r}"
            )
        values["restart_durations"] = tuple(
            positive_scalar("restart_durations", d) for d in restarts
        )
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def bounded(self, scenario) -> TimingSettings:
        """These settings with ``t_min`` / ``t_max`` set (the scenario's where ``None``).

        Raises:
            OutOfRangeError, NonFiniteError: a bound is not > 0, or ``t_max < t_min``.
        """
        t_min = positive_scalar("t_min", scenario.t_min if self.t_min is None else self.t_min)
        t_max = positive_scalar("t_max", scenario.t_max if self.t_max is None else self.t_max)
        _check_bounds(t_min, t_max)
        return dataclasses.replace(self, t_min=t_min, t_max=t_max)


def resolve_settings(
    function: str, settings: TimingSettings | None, options: dict, allowed=None
) -> TimingSettings:
    """``settings`` (default :class:`TimingSettings`) with the keyword ``options`` applied.

    Args:
        function: name of the calling function, for the error message.
        settings: a :class:`TimingSettings` or ``None``.
        options: field values overriding those of ``settings``.
        allowed: the field names accepted in ``options`` (default: every field).

    Raises:
        TypeError: an option that is not a field (as for an unknown keyword argument).
        InvalidArgumentError: ``settings`` is not a TimingSettings, or an invalid field.
    """
    if settings is None:
        settings = TimingSettings()
    elif not isinstance(settings, TimingSettings):
        raise InvalidArgumentError(
            f"settings: expected a TimingSettings, got {type(settings).__name__}"
        )
    names = allowed if allowed is not None else [f.name for f in dataclasses.fields(settings)]
    for name in options:
        if name not in names:
            raise TypeError(f"{function}() got an unexpected keyword argument {name!r}")
    return dataclasses.replace(settings, **options) if options else settings


def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InvalidArgumentError(f"{name}: expected an int, got {type(value).__name__}")
    if value < minimum:
        raise OutOfRangeError(f"{name}: must be >= {minimum}, got {value}")
    return int(value)


def _non_negative(name: str, value) -> float:
    number = finite_scalar(name, value)
    if number < 0.0:
        raise OutOfRangeError(f"{name}: must be >= 0 s, got {number}")
    return number


def _check_bounds(t_min: float, t_max: float) -> None:
    if t_max < t_min:
        raise OutOfRangeError(f"t_max: must be >= t_min = {t_min} s, got {t_max} s")
