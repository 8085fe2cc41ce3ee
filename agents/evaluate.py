"""Thin entry point: ``python agents/evaluate.py --policy runs/train-... --n-scenarios 50``.

Same options as ``dcm-gym evaluate``; the logic lives in :mod:`dcm_gym.training.evaluate`.
"""

import typer

from dcm_gym.jobs.evaluate import command

if __name__ == "__main__":
    typer.run(command)
