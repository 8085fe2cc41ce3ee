"""The ``dcm-gym`` console script: the demo, training, evaluation and the other jobs."""

from __future__ import annotations

import typer

from dcm_gym.jobs import baseline, bench, cache, demo, demonstrations, evaluate, rollout, train

app = typer.Typer(
    help="DCM/CoM planning, bounded CoM hulls and learned VRP placement (Mesesan et al. 2018).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)
app.command("demo")(demo.command)
app.command("demonstrations")(demonstrations.command)
app.command("train")(train.command)
app.command("evaluate")(evaluate.command)
app.command("baseline")(baseline.command)
app.command("rollout")(rollout.command)
app.command("bench")(bench.command)
app.add_typer(cache.app, name="cache")


if __name__ == "__main__":  # pragma: no cover
    app()
