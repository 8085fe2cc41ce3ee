"""Seeds of the randomized tests: fixed by default, settable, and always printed.

``seed_for(name, default)`` returns ``DCM_GYM_TEST_SEED_<NAME>`` or ``DCM_GYM_TEST_SEED`` when
set (an integer, or ``random`` for fresh entropy), else ``default`` (fresh entropy when
``default`` is None). It prints the seed and how to replay it; pytest shows the print with a
failing test's captured output, and the callers put the seed in their assertion messages.
"""

from __future__ import annotations

import os

import numpy as np


def seed_for(name: str, default: int | None = 0) -> int:
    """The seed of the random test ``name`` (see the module docstring)."""
    variable = f"DCM_GYM_TEST_SEED_{name.upper()}"
    text = os.environ.get(variable, os.environ.get("DCM_GYM_TEST_SEED", ""))
    if text.strip().lower() == "random" or (not text.strip() and default is None):
        seed = int(np.random.SeedSequence().entropy % 2**32)
    elif text.strip():
        try:
            seed = int(text)
        except ValueError:
            raise ValueError(
                f"{variable}: expected an integer seed or 'random', got {text!r}"
            ) from None
    else:
        seed = int(default)
    print(f"{name}: seed {seed} (replay with {variable}={seed})")
    return seed
