"""The ``dcm-gym`` console script: the demo, training, evaluation and the other jobs."""

from __future__ import annotations

import typer

from dcm_gym.jobs import baseline, bench, cache, demo, demonstrations, evaluate, rollout, train
from dcm_gym.jobs._options import guarded, one_line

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


def main(argv: list[str] | None = None) -> None:
    """The console script: ``app``, with usage errors as one line and exit status 2.

    A bad option value, an unknown option or command is printed as ``error: ...`` on stderr
    (like the commands' own errors) instead of typer's usage box.
    """
    import sys

    from typer.exceptions import TyperException

    try:
        code = app(args=argv, prog_name="dcm-gym", standalone_mode=False)
    except typer.Abort:
        typer.echo("error: aborted", err=True)
        sys.exit(1)
    except TyperException as exc:  # typer's click exceptions: usage errors and the like
        if not hasattr(exc, "format_message"):
            raise
        message = exc.format_message()
        if message:  # (no arguments: the help was printed, nothing to add)
            context = getattr(exc, "ctx", None)
            where = f"{context.command_path}: " if context is not None else ""
            typer.echo(f"error: {one_line(where + message)}", err=True)
        sys.exit(int(getattr(exc, "exit_code", 2)))
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    main()
