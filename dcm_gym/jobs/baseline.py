"""``dcm-gym baseline``: the paper's VRP placement workflow (Sections V-VI) on one scenario.

Rest VRPs (36) -> V_ini -> ``argmin_V g(V)`` (39) with Nelder-Mead (the paper's fminsearch
baseline) or CMA-ES; prints a paper-style report with the paper's numbers beside ours and
writes figures like the paper's Figs. 9 (contacts, normals, V_ini) and 10 (V_opt), plus the
cost history, under the run folder.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from dcm_gym._atomic import save_figure, write_text
from dcm_gym._validation import short
from dcm_gym.jobs._options import Overwrite, exit_on_error
from dcm_gym.runs import finish_run, make_run_dir

__all__ = ["command", "run_baseline", "format_report", "PAPER", "OPTIMIZERS"]

#: The paper's Section VI figures (Matlab fminsearch, TORO scenario, other hardware).
PAPER = {
    "rest_seconds": 0.43,
    "initial_cost": 0.5,
    "final_cost": 0.42,
    "iterations": 200,
    "seconds": 27.8,
}

OPTIMIZERS = ("nelder_mead", "cmaes")  # "nelder-mead" and "cma-es" accepted too


def run_baseline(
    scenario_name: str,
    out_dir: str | Path | None = None,
    optimizer: str = "nelder_mead",
    max_iterations: int = 200,
    *,
    seed: int = 0,
    plots: bool = True,
    progress: bool = False,
    overwrite: bool = False,
) -> dict:
    """Run rest VRPs and one optimizer on a scenario; write the report and figures.

    Args:
        scenario_name: a shipped scenario name, a YAML path or ``random-<seed>``.
        out_dir: run folder; default ``runs/baseline-<UTC time>``.
        optimizer: ``"nelder_mead"`` (or ``"nelder-mead"``) or ``"cmaes"``.
        max_iterations: optimizer iterations (Nelder-Mead steps or CMA-ES generations).
        seed: CMA-ES seed (Nelder-Mead is deterministic).
        plots: write the figures.
        progress: show a tqdm progress bar.
        overwrite: empty and reuse ``out_dir`` when it holds an earlier run.

    Returns:
        A JSON-ready dict: scenario, optimizer, rest_seconds, rest_feasible, initial_cost,
        final_cost, iterations, evaluations, seconds, history, V_ini, V_opt, paper, files,
        out_dir and the report text.

    Raises:
        ScenarioError: unknown scenario. InvalidArgumentError: unknown optimizer, or an
            ``out_dir`` that is a file or a non-empty folder (without ``overwrite``).
    """
    from dcm_gym import scenarios
    from dcm_gym.errors import InvalidArgumentError
    from dcm_gym.planning import cmaes, cost_model, nelder_mead, solve_rest_vrps
    from dcm_gym.planning.placement import ALIASES

    optimizer = ALIASES.get(str(optimizer).strip().lower(), optimizer)
    if optimizer not in OPTIMIZERS:
        raise InvalidArgumentError(
            f"optimizer: must be one of {OPTIMIZERS}, got {short(optimizer)}"
        )
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, int | np.integer):
        raise InvalidArgumentError(
            f"max_iterations: expected an integer, got {short(max_iterations)}"
        )
    if max_iterations < 1:
        raise InvalidArgumentError(f"max_iterations: must be >= 1, got {max_iterations}")
    scenario = scenarios.load(scenario_name)
    run_dir = make_run_dir("baseline", out_dir, overwrite=overwrite)  # after every check
    rest = solve_rest_vrps(scenario)
    V0 = rest.vrps[scenario.waypoint_stances]
    model = cost_model(scenario)

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=max_iterations, desc=f"{optimizer} on {scenario.name}", unit="it")

    def tick(_iteration: int, best: float) -> None:
        if bar is not None:
            bar.update(1)
            bar.set_postfix(g=f"{best:.4f}")

    if optimizer == "nelder_mead":
        result = nelder_mead(scenario, V0, max_iterations, cost_model=model, callback=tick)
    else:
        result = cmaes(scenario, V0, max_iterations, cost_model=model, seed=seed, callback=tick)
    if bar is not None:
        bar.close()
    initial = model.evaluate(V0)
    final = model.evaluate(result.V)
    summary = {
        "scenario": scenario.name,
        "optimizer": optimizer,
        "n_waypoints": scenario.n_waypoints,
        "n_stances": scenario.n_stances,
        "n_points": int(initial.n_points.sum()),
        "rest_seconds": rest.seconds,
        "rest_feasible": rest.feasible.tolist(),
        "initial_cost": result.initial_cost,
        "final_cost": result.cost,
        "initial_fractions": initial.feasible_fractions.tolist(),
        "final_fractions": final.feasible_fractions.tolist(),
        "iterations": result.iterations,
        "evaluations": result.evaluations,
        "seconds": result.seconds,
        "message": result.message,
        "history": result.history.tolist(),
        "V_ini": V0.tolist(),
        "V_opt": result.V.tolist(),
        "paper": dict(PAPER),
        "out_dir": str(run_dir),
    }
    files = []
    if plots:
        files = _write_figures(scenario, V0, result, model, run_dir)
    summary["files"] = [str(f) for f in files]
    summary["report"] = format_report(summary)
    write_text(run_dir / "report.md", summary["report"] + "\n")
    write_text(run_dir / "report.json", json.dumps(summary, indent=2))
    finish_run(run_dir)  # last: the COMPLETE marker lists every file above
    return summary


def _write_figures(scenario, V0, result, model, run_dir: Path) -> list[Path]:
    from dcm_gym.scenarios.plot import plot_cost_history, plot_scenario

    files = []
    fig, _ = plot_scenario(
        scenario,
        {"V_ini": V0},
        title=f"{scenario.name}: contacts, normals and V_ini (cf. paper Fig. 9)",
    )
    path = run_dir / "fig9_initial.png"
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    files.append(path)
    fig, _ = plot_scenario(
        scenario,
        {"V_ini": V0, "V_opt": result.V},
        hull_points=model.hull_points(result.V),
        title=(
            f"{scenario.name}: V_opt, g {result.initial_cost:.3f} -> {result.cost:.3f} "
            "(cf. paper Fig. 10); dots: hull points of V_opt"
        ),
    )
    path = run_dir / "fig10_optimal.png"
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    files.append(path)
    paper = (
        (PAPER["initial_cost"], PAPER["final_cost"]) if scenario.name == "toro_hemisphere" else None
    )
    fig, _ = plot_cost_history({result.method: result.history}, paper=paper)
    path = run_dir / "cost_history.png"
    save_figure(fig, path, dpi=120, bbox_inches="tight")
    files.append(path)
    return files


def format_report(summary: dict) -> str:
    """The paper-style report of :func:`run_baseline` as markdown text."""
    paper = summary["paper"]
    is_paper_case = summary["scenario"] == "toro_hemisphere"

    def beside(key: str, fmt: str) -> str:
        return f"{paper[key]:{fmt}}" if is_paper_case else "-"

    rows = [
        ("rest VRPs (36), s", f"{summary['rest_seconds']:.3f}", beside("rest_seconds", ".2f")),
        ("g(V_ini), eq. (38)", f"{summary['initial_cost']:.4f}", beside("initial_cost", ".2f")),
        ("g(V_opt)", f"{summary['final_cost']:.4f}", beside("final_cost", ".2f")),
        ("iterations", f"{summary['iterations']}", beside("iterations", "d")),
        ("g(V) evaluations", f"{summary['evaluations']}", "-"),
        ("optimization, s", f"{summary['seconds']:.2f}", beside("seconds", ".1f")),
    ]
    lines = [
        f"# Baseline: {summary['optimizer']} on {summary['scenario']}",
        "",
        f"{summary['n_stances']} stances, {summary['n_waypoints']} VRP waypoints, "
        f"{summary['n_points']} Algorithm-1 hull points; rest VRPs statically feasible: "
        f"{all(summary['rest_feasible'])}; stop: {summary['message'].rstrip('.')}.",
        "",
        "| quantity | this run | paper (Matlab fminsearch, Sec. VI) |",
        "|---|---|---|",
    ]
    lines += [f"| {name} | {ours} | {theirs} |" for name, ours, theirs in rows]
    lines.append("")
    lines.append(
        "Feasible share per waypoint, V_ini: "
        + " ".join(f"{f:.2f}" for f in summary["initial_fractions"])
    )
    lines.append(
        "Feasible share per waypoint, V_opt: "
        + " ".join(f"{f:.2f}" for f in summary["final_fractions"])
    )
    if is_paper_case:
        lines.append("")
        lines.append(
            "The paper's times are Matlab on other hardware; its reach limits and solver "
            "tolerances are not given, so g values are comparable in kind, not digit for digit."
        )
    return "\n".join(lines)


def command(
    scenario: Annotated[str, typer.Option("--scenario", "-s", help="scenario name")] = (
        "toro_hemisphere"
    ),
    optimizer: Annotated[
        str, typer.Option("--optimizer", "-o", help="nelder_mead (paper) or cmaes")
    ] = "nelder_mead",
    out: Annotated[
        Path | None, typer.Option("--out", help="run folder (default runs/baseline-*)")
    ] = None,
    iterations: Annotated[int, typer.Option("--iterations", "-n", help="iterations")] = 200,
    seed: Annotated[int, typer.Option("--seed", help="CMA-ES seed")] = 0,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="skip the figures")] = False,
    overwrite: Overwrite = False,
) -> None:
    """Rest VRPs, then minimize g(V) (paper Sec. VI); print the report, write figures."""
    with exit_on_error():
        summary = run_baseline(
            scenario,
            out,
            optimizer=optimizer,
            max_iterations=iterations,
            seed=seed,
            plots=not no_plots,
            progress=True,
            overwrite=overwrite,
        )
    typer.echo(summary["report"])
    typer.echo("")
    for path in summary["files"] + [str(Path(summary["out_dir"]) / "report.json")]:
        typer.echo(f"wrote {path}")
