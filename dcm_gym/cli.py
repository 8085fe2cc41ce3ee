"""The ``dcm-gym`` console script: the demo, training, evaluation and the other jobs."""

from __future__ import annotations

import typer

from dcm_gym.jobs import baseline, bench, cache, demo, demonstrations, evaluate, rollout, train
from dcm_gym.jobs._options import guarded

app = typer.Typer(
    help="DCM/CoM planning, bounded CoM hulls and learned VRP placement (Mesesan et al. 2018).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)
# every command runs inside the one error context: bad input is one line on stderr, exit 2
app.command("demo")(guarded(demo.command))
app.command("demonstrations")(guarded(demonstrations.command))
app.command("train")(guarded(train.command))
app.command("evaluate")(guarded(evaluate.command))
app.command("baseline")(guarded(baseline.command))
app.command("rollout")(guarded(rollout.command))
app.command("bench")(guarded(bench.command))
app.add_typer(cache.app, name="cache")


if __name__ == "__main__":  # pragma: no cover
    app()
