"""Exception hierarchy of dcm_gym.

Every public function validates its arguments and raises one of these, naming the argument
and what was wrong with it. Invalid-input errors subclass :class:`ValueError` so callers may
catch either.
"""

from __future__ import annotations

__all__ = [
    "DcmGymError",
    "InvalidArgumentError",
    "ShapeError",
    "NonFiniteError",
    "OutOfRangeError",
    "ScenarioError",
    "ConfigError",
    "SolverError",
    "InfeasibleError",
    "BudgetExhaustedError",
    "MissingDependencyError",
]


class DcmGymError(Exception):
    """Base class of every error raised by dcm_gym."""


class InvalidArgumentError(DcmGymError, ValueError):
    """An argument has a wrong value, shape or type."""


class ShapeError(InvalidArgumentError):
    """An array argument has the wrong shape."""


class NonFiniteError(InvalidArgumentError):
    """An array argument contains NaN or infinity."""


class OutOfRangeError(InvalidArgumentError):
    """A value lies outside its allowed range (for example a non-positive duration)."""


class ScenarioError(InvalidArgumentError):
    """A scenario name is unknown or a scenario file is malformed."""


class ConfigError(InvalidArgumentError):
    """A configuration file is malformed."""


class SolverError(DcmGymError, RuntimeError):
    """A numerical solver failed; the message carries its status."""


class InfeasibleError(DcmGymError):
    """A planning problem has no solution within the given bounds."""


class BudgetExhaustedError(InfeasibleError):
    """A search ran out of its time or evaluation budget before it found a solution.

    An :class:`InfeasibleError`: callers that treat "no plan" alike need no new branch; the
    message says that the budget ran out and what was tried (no proof of infeasibility).
    """


class MissingDependencyError(DcmGymError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""
