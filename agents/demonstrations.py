"""Thin entry point: ``python agents/demonstrations.py --count 600 --out demos.npz ...``.

Same options as ``dcm-gym demonstrations``; the logic lives in :mod:`dcm_gym.training.imitation`.
"""

import typer

from dcm_gym.jobs.demonstrations import command

if __name__ == "__main__":
    typer.run(command)
