"""Alias of :mod:`dcm_gym.runs` (run folders), kept for the jobs that import it from here."""

from __future__ import annotations

from dcm_gym.runs import make_run_dir

__all__ = ["make_run_dir"]
