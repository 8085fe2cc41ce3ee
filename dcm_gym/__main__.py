"""``python -m dcm_gym``: the ``dcm-gym`` console script (:mod:`dcm_gym.cli`)."""

from __future__ import annotations

from dcm_gym.cli import main

if __name__ == "__main__":
    main()
