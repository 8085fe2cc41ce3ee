"""Thin entry point: ``python agents/train.py --algo ppo --config configs/ppo.yml ...``.

Same options as ``dcm-gym train``; the logic lives in :mod:`dcm_gym.training`.
"""

import typer

from dcm_gym.jobs.train import command

if __name__ == "__main__":
    typer.run(command)
