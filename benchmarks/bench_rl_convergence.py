"""RL baselines run to convergence over seeds (issue 19, item 5): train, then report.

Each job is one method and one seed, trained and evaluated by ``agents/baselines.py`` into
``<root>/<method>-seed<k>/`` (``results.json``, the run folders, the tables); a job whose
``results.json`` exists is not run again, so an interrupted sweep resumes where it stopped
(the interrupted job's partial folder is removed and the job run again from its start).
The report combines every job folder under ``<root>`` with
:func:`dcm_gym.training.seeds.summarize_seeds`: per method and suite the mean g over seeds and
its spread, and per run the change of the validation curve over its last 30 % of env steps
(flat: a change within 0.01 of g, or within 2 standard errors of 0), with a figure of every
run's curves.

Run (about 35 min per PPO seed at 1M steps and 60 min per SAC seed at 200k on one core)::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_rl_convergence.py \
        --root runs/rl-converged --jobs ppo:0,sac:0,ppo:1,ppo:2 --workers 2
    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_rl_convergence.py \
        --root runs/rl-converged --report-only --figure docs/figures/rl_converged_curves.png

Defaults: PPO 1,000,000 env steps, SAC 200,000, BC + PPO 1,000,000 (the issue's least
budgets); ``bc`` is the behaviour-cloned actor alone (0 env steps: the pretraining run's
0-step checkpoint); suites ``standard`` and ``hard``; the first 6 scenes of each suite rolled
out.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from dcm_gym._atomic import save_figure, write_text
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.training.baselines import parse_overrides, plot_curve
from dcm_gym.training.seeds import FLAT_TOLERANCE, NOISE_FACTOR, TAIL, summarize_seeds

METHODS = ("ppo", "sac", "bc", "bc+ppo")
BUDGETS = {"ppo": 1_000_000, "sac": 200_000, "bc": 0, "bc+ppo": 1_000_000}
ROOT = Path(__file__).resolve().parents[1]


def parse_jobs(parser, text: str) -> list[tuple[str, int]]:
    """``method:seed,...`` as a list of (method, seed), checked before anything runs."""
    jobs = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        method, sep, seed = item.partition(":")
        if not sep or method not in METHODS or not seed.isdigit():
            parser.error(f"--jobs: expected METHOD:SEED with METHOD in {METHODS}, got {item!r}")
        jobs.append((method, int(seed)))
    if len(set(jobs)) != len(jobs):
        parser.error(f"--jobs: a job appears twice in {text!r}")
    return jobs


def parse_budgets(parser, values: list[str]) -> dict[str, int]:
    budgets = dict(BUDGETS)
    for value in values:
        method, sep, steps = value.partition("=")
        bad = not sep or method not in METHODS or method == "bc" or not steps.isdigit()
        if bad or int(steps) < 1:
            parser.error(f"--budget: expected METHOD=STEPS (not bc, STEPS >= 1), got {value!r}")
        budgets[method] = int(steps)
    return budgets


def check_settings(parser, root: Path, overrides: dict) -> None:
    """One experiment setting per root: refuse jobs whose --set differs from the root's."""
    path = root / "settings.json"
    recorded = json.loads(path.read_text())["overrides"] if path.is_file() else None
    if recorded is None and any(root.glob("*-seed*/results.json")):
        recorded = {}  # a root of runs made before settings.json: the experiment files as-is
    if recorded is not None and recorded != overrides:
        parser.error(
            f"--set: {root} holds runs with the overrides {recorded}, not {overrides}; "
            "give each setting a root of its own"
        )


def job_dir(root: Path, method: str, seed: int) -> Path:
    return root / f"{method}-seed{seed}"


def run_job(root: Path, method: str, seed: int, budget: int, args) -> tuple[str, int, float]:
    """Train and evaluate one (method, seed) with agents/baselines.py; its log beside it."""
    out = job_dir(root, method, seed)
    command = [
        sys.executable,
        str(ROOT / "agents" / "baselines.py"),
        "--out",
        str(out),
        "--method",
        method,
        *(["--budget", f"{method}={budget}"] if method != "bc" else []),
        "--seed",
        str(seed),
        "--workers",
        "1",
        "--no-progress",
    ]
    for suite in args.suites:
        command += ["--suite", suite]
    if args.rollout_limit > 0:
        command += ["--rollouts", "--rollout-limit", str(args.rollout_limit)]
    for path in args.demonstrations:
        command += ["--demonstrations", path]
    for item in args.set:
        command += ["--set", item]
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    if out.exists():  # an interrupted job (no results.json): start it again from scratch
        print(f"{method}:{seed}: removing the interrupted run in {out}", flush=True)
        shutil.rmtree(out)
    started = time.perf_counter()
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(root / f"{method}-seed{seed}.log", "w") as log:
        code = subprocess.call(command, stdout=log, stderr=subprocess.STDOUT, env=env)
    return f"{method}:{seed}", code, time.perf_counter() - started


def load_results(root: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(root.glob("*-seed*/results.json"))]


def _spread(entry: dict) -> str:
    if entry["n_seeds"] > 1:
        return f"{entry['mean_g']:.3f} ± {entry['std_g']:.3f}"
    return f"{entry['mean_g']:.3f}"


def report(summary: dict) -> str:
    """Markdown: one row per method (suite g over seeds) and one per run (its curve)."""
    groups = list(dict.fromkeys(g for info in summary.values() for g in info["groups"]))
    header = "| Method | seeds | env steps | wall time per seed |"
    rule = "|---|---|---:|---:|"
    for group in groups:
        header += f" `{group}` mean g | median g | rollouts |"
        rule += "---:|---:|---:|"
    lines = [header, rule]
    for info in summary.values():
        minutes = np.mean(info["wall_seconds"]) / 60
        line = (
            f"| {info['label']} | {', '.join(map(str, info['seeds']))} | "
            f"{int(np.mean(info['env_steps'])):,} | {minutes:.0f} min |"
        )
        for group in groups:
            entry = info["groups"].get(group)
            if entry is None:
                line += " - | - | - |"
                continue
            rolled = (
                f"{entry['rollout_successes']}/{entry['n_rollouts']}"
                if "n_rollouts" in entry
                else "-"
            )
            line += f" {_spread(entry)} | {entry['median_g']:.3f} | {rolled} |"
        lines.append(line)
    lines += [
        "",
        f"Validation curves over the last {TAIL:.0%} of each run's env steps (EvalCallback "
        "means on held-out generated scenes; drift = the fitted line's change across the "
        f"window ± its standard error, flat when |drift| <= {FLAT_TOLERANCE} or within "
        f"{NOISE_FACTOR:.0f} standard errors of 0):",
        "",
        "| Method | seed | env steps | evaluations in the window | mean return there | drift | "
        "flat | training return there | its drift |",
        "|---|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    for info in summary.values():
        for seed, run in info["runs"].items():
            curve = run["curve"]
            drift = (
                "-"
                if curve["drift"] is None
                else f"{curve['drift']:+.4f} ± {curve['drift_error']:.4f}"
            )
            last = "-" if curve["last"] is None else f"{curve['last']:.4f}"
            verdict = "-" if curve["drift"] is None else ("yes" if run["flat"] else "no")
            train = run["train_curve"]
            train_last = "-" if train["last"] is None else f"{train['last']:.4f}"
            train_drift = "-" if train["drift"] is None else f"{train['drift']:+.4f}"
            lines.append(
                f"| {info['label']} | {seed} | {run['env_steps']:,} | {curve['points']} | "
                f"{last} | {drift} | {verdict} | {train_last} | "
                f"{train_drift} |"
            )
    return "\n".join(lines)


def figure(path: Path, results: list[dict]) -> str:
    """Validation return (markers) and training return (running mean) of every run."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4))
    FigureCanvasAgg(fig)
    # one panel per method that trained (bc's curve is its 0-step evaluation alone)
    methods = [m for m in METHODS if any(m in r["methods"] for r in results) and m != "bc"]
    axes = [fig.add_subplot(1, len(methods), i + 1) for i in range(len(methods))]
    for ax, method in zip(axes, methods, strict=True):
        label = method
        for result in results:
            info = result["methods"].get(method)
            if info is None:
                continue
            seed, label = result["seed"], info["label"]
            plot_curve(
                ax,
                info["curve"],
                f"seed {seed} train",
                f"seed {seed} validation",
                max_window=2000,
                share=20,
                eval_style=".",
                alpha=0.5,
            )
            end = float(info["env_steps"])
            ax.axvspan(end * (1 - TAIL), end, color="0.92", zorder=0)
        ax.set_title(label)
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    axes[0].set_ylabel("episode return (-g)")
    fig.suptitle(f"RL baselines to convergence (shaded: the last {TAIL:.0%} of each run)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return str(path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default="runs/rl-converged", help="folder of the job folders")
    parser.add_argument("--jobs", default="", help="METHOD:SEED,... to train (skip done ones)")
    parser.add_argument("--budget", action="append", default=[], help="METHOD=STEPS")
    parser.add_argument("--workers", type=int, default=1, help="jobs run at once")
    parser.add_argument("--suites", nargs="+", default=["standard", "hard"])
    parser.add_argument("--rollout-limit", type=int, default=6, help="0: no rollouts")
    parser.add_argument("--demonstrations", nargs="*", default=[], help="for bc+ppo")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        help="experiment override of every job (agents/baselines.py --set), recorded in "
        "<root>/settings.json: one root per setting",
    )
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument("--figure", default=None, help="PNG of the curves (default in root)")
    args = parser.parse_args()
    if args.workers < 1:
        parser.error(f"--workers: must be >= 1, got {args.workers}")
    if args.rollout_limit < 0:
        parser.error(f"--rollout-limit: must be >= 0, got {args.rollout_limit}")
    root = Path(args.root)
    jobs = [] if args.report_only else parse_jobs(parser, args.jobs)
    budgets = parse_budgets(parser, args.budget)
    if any(method in ("bc", "bc+ppo") for method, _ in jobs) and not args.demonstrations:
        parser.error("--demonstrations: bc and bc+ppo jobs need the demonstration .npz files")
    for path in args.demonstrations:
        if not Path(path).is_file():
            parser.error(f"--demonstrations: no file {path!r}")
    try:
        overrides = parse_overrides(args.set)
    except InvalidArgumentError as error:
        parser.error(f"--set: {error}")
    todo = [(m, s) for m, s in jobs if not (job_dir(root, m, s) / "results.json").is_file()]
    if todo:
        check_settings(parser, root, overrides)
        root.mkdir(parents=True, exist_ok=True)
        write_text(root / "settings.json", json.dumps({"overrides": overrides}, indent=2))
        with ThreadPoolExecutor(max_workers=args.workers) as pool:
            futures = [pool.submit(run_job, root, m, s, budgets[m], args) for m, s in todo]
            for future in futures:
                name, code, seconds = future.result()
                print(f"{name}: exit {code} after {seconds / 60:.1f} min", flush=True)
    results = load_results(root)
    if not results:
        parser.error(f"--root: no <method>-seed<k>/results.json under {root}")
    summary = summarize_seeds(results)
    summary = {m: summary[m] for m in METHODS if m in summary}  # the table in METHODS order
    recorded = root / "settings.json"
    overrides = json.loads(recorded.read_text())["overrides"] if recorded.is_file() else {}
    text = f"Experiment overrides of every run under `{root}`: {overrides or 'none'}\n\n"
    text += report(summary)
    path = Path(args.figure) if args.figure else root / "curves.png"
    figure(path, results)
    write_text(root / "summary.json", json.dumps(summary, indent=2))
    print(text)
    print(f"\nfigure: {path}")


if __name__ == "__main__":
    main()
