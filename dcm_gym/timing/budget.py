"""One time and evaluation budget shared by several duration searches (one placement).

A caller that runs :func:`~dcm_gym.timing.plan_durations` more than once for one placement
(the rollout path tries several torso margins, then the plan without the torso check) gives
each search what is left of one budget: :attr:`TimingSettings.time_budget` seconds and
:attr:`TimingSettings.max_evaluations` evaluations in all, so that the placement gets its
answer, durations or :class:`~dcm_gym.errors.BudgetExhaustedError`, within the budget.
"""

from __future__ import annotations

import time

from dcm_gym.errors import BudgetExhaustedError
from dcm_gym.timing.settings import BUDGET_RESERVE, TimingSettings, resolve_settings

__all__ = ["SharedBudget"]


class SharedBudget:
    """What is left of one placement's duration-search budget.

    Args:
        options: the keyword arguments the caller forwards to ``plan_durations`` (``settings``
            and/or TimingSettings fields); their ``time_budget`` and ``max_evaluations`` (or
            the defaults) are the budget.
        label: what the budget is for, for the error message (a scenario name).
    """

    def __init__(self, options: dict, label: str = "") -> None:
        fields = {k: v for k, v in options.items() if k in ("time_budget", "max_evaluations")}
        settings = resolve_settings("plan_durations", options.get("settings"), fields)
        self._settings: TimingSettings = settings
        self.started = time.perf_counter()
        self.evaluations = 0
        self.tried: list[str] = []
        self.label = label

    def options(self, options: dict) -> dict:
        """``options`` with the budget left, for the next search.

        Raises:
            BudgetExhaustedError: nothing is left.
        """
        left = dict(options)
        total_time, total_evals = self._settings.time_budget, self._settings.max_evaluations
        if total_time is not None:
            # the whole budget's reserve is kept back from the searches (BUDGET_RESERVE)
            remaining = total_time * (1.0 - BUDGET_RESERVE) - (time.perf_counter() - self.started)
            if remaining <= 0.0:
                raise self.error(f"{total_time:g} s")
            left["time_budget"] = remaining
        if total_evals is not None:
            remaining_evals = total_evals - self.evaluations
            if remaining_evals <= 0:
                raise self.error(f"{total_evals} evaluations")
            left["max_evaluations"] = remaining_evals
        return left

    def elapsed(self) -> float:
        """Wall seconds since the budget started."""
        return time.perf_counter() - self.started

    def spent(self, what: str, evaluations: int) -> None:
        """Record a finished search: what it was and how many evaluations it used."""
        self.tried.append(what)
        self.evaluations += int(evaluations)

    def limits(self) -> str:
        """The budget as words: ``"30 s"``, ``"500 evaluations"``, both, or ``"budget"``."""
        total_time, total_evals = self._settings.time_budget, self._settings.max_evaluations
        parts = [f"{total_time:g} s"] if total_time is not None else []
        parts += [f"{total_evals} evaluations"] if total_evals is not None else []
        return " / ".join(parts) or "budget"

    def error(self, spent: str, cause: BaseException | None = None) -> BudgetExhaustedError:
        """The error of a placement whose budget ran out (``cause``: the search's own)."""
        tried = "; ".join(self.tried) if self.tried else "nothing else"
        inner = f" The last search: {cause}" if cause is not None else ""
        error = BudgetExhaustedError(
            f"the duration planner ran out of its budget ({spent}) for {self.label!r} after "
            f"{time.perf_counter() - self.started:.1f} s; searched before: {tried}.{inner}"
        )
        error.report = {
            "budget_exhausted": True,
            "seconds": time.perf_counter() - self.started,
            "tried": list(self.tried),
        }
        return error
