"""RL baselines on the scene suites: PPO, SAC, behaviour cloning and BC+PPO by training budget.

:func:`run_baselines` trains every method with :func:`dcm_gym.training.train`, then evaluates
each trained policy with :func:`dcm_gym.training.evaluate.run_comparison` on the named suites
(and a user's scenes), and writes::

    <out>/runs/<method>/           the training run folders (model, VecNormalize, config.yml,
                                   monitor/, eval/); BC's policy is ``runs/bc+ppo/bc_policy``
    <out>/experiments/<method>.yml the experiment file each run used (demonstrations filled in)
    <out>/eval/<method>/           run_comparison's output (results.json, table.md ...)
    <out>/table_<group>.md         one table per suite: method, env steps, wall time, mean and
                                   median g, rollout success (when rolled out)
    <out>/results.json             budgets, learning curves, per-group statistics and rows
    <out>/learning_curves.png      training return against env steps of all methods

The methods:

- ``ppo`` / ``sac``: RL alone on ``-g`` (``configs/experiments/rl_only.yml``).
- ``bc+ppo``: behaviour cloning on demonstration ``.npz`` files, then PPO fine-tuning
  (``configs/experiments/shipped.yml``).
- ``bc``: the behaviour-cloned actor without fine-tuning: the 0-step checkpoint that
  :func:`train` saves right after pretraining (``checkpoints/model_0_steps.zip``), taken from
  the ``bc+ppo`` run (or, without ``bc+ppo``, from a run of the smallest PPO budget, one
  rollout, whose fine-tuned model is not reported). Its env-step budget is 0 and its wall
  time is the pretraining time; the demonstrations' collection is not counted.

The env steps reported are ``num_timesteps`` of the evaluated model (SB3 rounds a budget up
to whole rollouts), not the budget asked for.
"""

from __future__ import annotations

import json
import re
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dcm_gym._atomic import save_figure, write_text
from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "BASELINE_METHODS",
    "DEFAULT_BUDGETS",
    "run_baselines",
    "learning_curve",
    "plot_curve",
]

BASELINE_METHODS = ("ppo", "sac", "bc", "bc+ppo")

# Env steps per method: about 20-25 minutes each on 2 cores at the rates of docs/results_rl.md.
DEFAULT_BUDGETS = {"ppo": 20_000, "sac": 10_000, "bc": 0, "bc+ppo": 4_096}

_ALGO = {"ppo": "ppo", "sac": "sac", "bc": "ppo", "bc+ppo": "ppo"}
_EXPERIMENT = {"ppo": "rl_only.yml", "sac": "rl_only.yml", "bc": "shipped.yml"}
_EXPERIMENT["bc+ppo"] = "shipped.yml"
_LABELS = {"ppo": "PPO (RL only)", "sac": "SAC (RL only)", "bc": "BC", "bc+ppo": "BC + PPO"}


_MERGED_SECTIONS = ("env_kwargs", "eval_env_kwargs", "hyperparams")
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` / ``SECTION.KEY=VALUE`` strings as experiment overrides.

    ``SECTION`` is one of ``env_kwargs``, ``eval_env_kwargs`` (the training and validation
    envs) or ``hyperparams`` (rl-zoo3 overrides of ``configs/<algo>.yml``), merged key by key
    into the experiment file; a plain ``KEY`` (e.g. ``eval_freq``) replaces the file's value.
    Values are read as YAML (``1000`` an int, ``3e-4`` a float, ``[64, 64]`` a list); a
    non-finite number is refused.

    Raises:
        InvalidArgumentError: an item without ``=``, an empty key or value, an unknown
            section, or the same key set twice.
    """
    overrides: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key, text = key.strip(), text.strip()
        section, dot, name = key.partition(".")
        if not sep or not key or not text or (dot and (not name or "." in name)):
            raise InvalidArgumentError(
                f"set: expected KEY=VALUE or SECTION.KEY=VALUE, got {item!r}"
            )
        if dot and section not in _MERGED_SECTIONS:
            raise InvalidArgumentError(
                f"set: unknown section {section!r} in {item!r}; expected one of {_MERGED_SECTIONS}"
            )
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise InvalidArgumentError(f"set: {item!r}: value is not YAML ({error})") from None
        if isinstance(value, str) and _NUMBER.fullmatch(value):
            value = float(value)  # YAML 1.1 reads 3e-4 (no dot) as a string
        if isinstance(value, float) and not np.isfinite(value):
            raise InvalidArgumentError(f"set: {item!r}: the value must be finite")
        target = overrides.setdefault(section, {}) if dot else overrides
        field = name if dot else key
        if not isinstance(target, dict) or field in target or (not dot and key in _MERGED_SECTIONS):
            raise InvalidArgumentError(f"set: {key!r} is set twice or clashes with a section")
        target[field] = value
    return overrides


def _configs_dir() -> Path:
    return Path(__file__).resolve().parents[2] / "configs"


def run_baselines(
    out_dir: str | Path,
    methods: Sequence[str] = BASELINE_METHODS,
    budgets: Mapping[str, int] | None = None,
    suites: Sequence[str] = ("standard", "hard"),
    seed: int = 0,
    demonstrations: Sequence[str | Path] | None = None,
    progress: bool = True,
    workers: int = 1,
    *,
    scenario_paths: Sequence[str | Path] = (),
    rollouts: bool = False,
    rollout_limit: int | None = None,
    n_envs: int | None = None,
    experiment_overrides: Mapping[str, Any] | None = None,
    configs_dir: str | Path | None = None,
    figures: bool = True,
) -> dict[str, Any]:
    """Train each method, evaluate it on the suites, and write tables, JSON and a figure.

    Args:
        out_dir: output folder (created).
        methods: subset of :data:`BASELINE_METHODS`.
        budgets: env steps per method (merged over :data:`DEFAULT_BUDGETS`); ``bc`` is always
            0 (no RL), the others must be >= 1.
        suites: shipped suites to evaluate on (:func:`dcm_gym.scenarios.suite`).
        seed: seed of the training runs.
        demonstrations: ``.npz`` files for ``bc`` / ``bc+ppo``; default those named by
            ``configs/experiments/shipped.yml`` (``runs/demonstrations/*.npz``).
        progress: progress bars of training and evaluation.
        workers: worker processes of each evaluation (training is serial).
        scenario_paths: a user's scenario YAML files to evaluate on too (group ``user``).
        rollouts: roll the placements out in PyBullet (``rollout success`` column).
        rollout_limit: roll out only the first ``rollout_limit`` scenes of each group.
        n_envs: overrides the agent configs' ``n_envs``.
        experiment_overrides: top-level keys replacing those of every experiment file
            (e.g. ``{"eval_freq": 0}``); ``env_kwargs`` / ``eval_env_kwargs`` /
            ``hyperparams`` mappings are merged key by key (see :func:`parse_overrides`).
        configs_dir: folder with ``ppo.yml``, ``sac.yml`` and ``experiments/``; default the
            repository's ``configs``.
        figures: write ``learning_curves.png``.

    Returns:
        ``{"out_dir", "methods" (method -> budget, curve, per-group statistics, folders),
        "tables" (group -> markdown), "rows" (every evaluation row, with ``baseline``),
        "figures"}``; the same is in ``results.json``.

    Raises:
        InvalidArgumentError: unknown method, bad budget, no evaluation scene, or ``bc`` /
            ``bc+ppo`` with no demonstrations given or found.
    """
    from dcm_gym.training.evaluate import run_comparison
    from dcm_gym.training.train import train

    if isinstance(methods, str):
        methods = [methods]
    unknown = set(methods) - set(BASELINE_METHODS)
    methods = [m for m in BASELINE_METHODS if m in set(methods)]
    if not methods or unknown:
        raise InvalidArgumentError(f"methods: expected a non-empty subset of {BASELINE_METHODS}")
    extra = set(budgets or {}) - set(BASELINE_METHODS)
    if extra:
        raise InvalidArgumentError(f"budgets: unknown methods {sorted(extra)}")
    steps = {**DEFAULT_BUDGETS, **dict(budgets or {})}
    if int(steps["bc"]) != 0:
        raise InvalidArgumentError(f"budgets['bc']: bc trains no RL steps, got {steps['bc']}")
    for method in methods:
        if method != "bc" and int(steps[method]) < 1:
            raise InvalidArgumentError(f"budgets[{method!r}]: must be >= 1, got {steps[method]}")
    if isinstance(suites, str) or isinstance(scenario_paths, str | Path):
        raise InvalidArgumentError("suites and scenario_paths: expected lists, got one string")
    if not suites and not scenario_paths:
        raise InvalidArgumentError("suites, scenario_paths: no scene to evaluate on")
    configs = Path(configs_dir) if configs_dir is not None else _configs_dir()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    # bc needs a pretraining run: the bc+ppo run, or one of the smallest PPO budget.
    trainings = [m for m in methods if m != "bc"]
    if "bc" in methods and "bc+ppo" not in methods:
        trainings.append("bc+ppo")
    results: dict[str, dict[str, Any]] = {}
    runs: dict[str, Any] = {}
    for method in trainings:
        experiment = _write_experiment(
            out, method, configs, demonstrations, experiment_overrides or {}
        )
        budget = int(steps[method]) if method in methods else 1
        runs[method] = train(
            _ALGO[method],
            configs / f"{_ALGO[method]}.yml",
            timesteps=budget,
            seed=seed,
            out=out / "runs" / method,
            experiment=experiment,
            n_envs=n_envs,
            progress_bar=progress,
        )
    for method in methods:
        run = runs["bc+ppo" if method == "bc" else method]
        record = yaml.safe_load(run.config_path.read_text()) or {}
        pretrain_seconds = float((record.get("pretrain") or {}).get("seconds", 0.0))
        if method == "bc":
            policy_dir = _bc_policy(run.run_dir, record)
            learn_seconds = 0.0
            curve = learning_curve(run.run_dir, upto=0)
        else:
            policy_dir = run.run_dir
            learn_seconds = float(run.seconds)
            curve = learning_curve(run.run_dir)
        results[method] = {
            "label": _LABELS[method],
            "algo": _ALGO[method],
            "budget_requested": int(steps[method]) if method != "bc" else 0,
            "env_steps": _num_timesteps(policy_dir / "model.zip"),
            "pretrain_seconds": pretrain_seconds,
            "learn_seconds": learn_seconds,
            "wall_seconds": pretrain_seconds + learn_seconds,
            "n_demonstrations": (record.get("pretrain") or {}).get("n_demonstrations"),
            "run_dir": str(run.run_dir),
            "policy_dir": str(policy_dir),
            "curve": curve,
        }

    rows: list[dict[str, Any]] = []
    for method in methods:
        report = run_comparison(
            out / "eval" / method,
            policy_path=results[method]["policy_dir"],
            n_scenarios=0,
            include_toro=False,
            suites=list(suites),
            scenario_paths=list(scenario_paths),
            methods=("policy",),
            progress=progress,
            figures=False,
            rollouts=rollouts,
            rollout_limit=rollout_limit,
            workers=workers,
        )
        results[method]["eval_dir"] = report["out_dir"]
        results[method]["groups"] = {
            group: stats["policy"] for group, stats in report["groups"].items()
        }
        rows += [{"baseline": method, **row} for row in report["rows"]]

    groups = list(dict.fromkeys(r["group"] for r in rows))
    tables = {group: _table(group, methods, results, rows) for group in groups}
    for group, table in tables.items():
        write_text(out / f"table_{group}.md", table + "\n")
    written = [_curve_figure(out / "learning_curves.png", methods, results)] if figures else []
    summary = {
        "out_dir": str(out),
        "seed": int(seed),
        "suites": list(suites),
        "scenario_paths": [str(p) for p in scenario_paths],
        "rollouts": bool(rollouts),
        "rollout_limit": rollout_limit,
        "overrides": dict(experiment_overrides or {}),
        "methods": results,
        "tables": tables,
        "figures": written,
        "rows": rows,
    }
    write_text(out / "results.json", json.dumps(summary, indent=2))
    return summary


def learning_curve(run_dir: str | Path, upto: int | None = None) -> dict[str, list[float]]:
    """Training and validation curves of a run, against env steps.

    ``train_steps`` / ``train_return``: every training episode of the Monitor logs (all envs,
    in time order), at the cumulative env steps where it ended, with its return (``-g`` of the
    placement for one-step episodes). ``eval_steps`` / ``eval_return``: the EvalCallback means
    (``eval/evaluations.npz``). ``upto`` keeps the points at or before that many steps.
    """
    from dcm_gym.training.evaluate import read_monitor_logs

    run = Path(run_dir)
    ends, returns, lengths = [], [], []
    for log in read_monitor_logs(run / "monitor"):
        if "t" in log and "r" in log and "l" in log:
            ends.append(log["t"])
            returns.append(log["r"])
            lengths.append(log["l"])
    curve: dict[str, list[float]] = {"train_steps": [], "train_return": []}
    if ends:
        t = np.concatenate(ends)
        order = np.argsort(t, kind="stable")
        steps = np.cumsum(np.concatenate(lengths)[order])
        curve["train_steps"] = [float(s) for s in steps]
        curve["train_return"] = [float(r) for r in np.concatenate(returns)[order]]
    curve["eval_steps"], curve["eval_return"] = [], []
    evaluations = run / "eval" / "evaluations.npz"
    if evaluations.is_file():
        with np.load(evaluations) as data:
            curve["eval_steps"] = [float(s) for s in data["timesteps"]]
            curve["eval_return"] = [float(np.mean(r)) for r in data["results"]]
    if upto is not None:
        for x, y in (("train_steps", "train_return"), ("eval_steps", "eval_return")):
            keep = [i for i, s in enumerate(curve[x]) if s <= upto]
            curve[x] = [curve[x][i] for i in keep]
            curve[y] = [curve[y][i] for i in keep]
    return curve


def _write_experiment(out, method, configs, demonstrations, overrides) -> Path:
    """The method's experiment file with the demonstrations and overrides filled in."""
    settings = yaml.safe_load((configs / "experiments" / _EXPERIMENT[method]).read_text()) or {}
    for key, value in overrides.items():
        if key in _MERGED_SECTIONS and isinstance(value, Mapping):
            settings[key] = {**(settings.get(key) or {}), **value}
        else:
            settings[key] = value
    if method in ("bc", "bc+ppo"):
        pretrain = dict(settings.get("pretrain") or {})
        if demonstrations is not None:
            pretrain["demonstrations"] = [str(Path(p).resolve()) for p in demonstrations]
        files = pretrain.get("demonstrations") or []
        files = [files] if isinstance(files, str) else list(files)
        if not files or not all(Path(f).is_file() for f in files):
            raise InvalidArgumentError(
                f"demonstrations: {method} needs demonstration .npz files; got {files} "
                "(collect them with `dcm-gym demonstrations`, see shipped.yml)"
            )
        settings["pretrain"] = pretrain
    else:
        settings.pop("pretrain", None)
    path = out / "experiments" / f"{method}.yml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(settings, sort_keys=False))
    return path


def _bc_policy(run_dir: Path, record: dict) -> Path:
    """A policy folder of the 0-step (behaviour-cloned) checkpoint of a pretraining run."""
    folder = run_dir / "bc_policy"
    folder.mkdir(exist_ok=True)
    shutil.copyfile(run_dir / "checkpoints" / "model_0_steps.zip", folder / "model.zip")
    stats = run_dir / "checkpoints" / "model_vecnormalize_0_steps.pkl"
    if stats.is_file():
        shutil.copyfile(stats, folder / "vecnormalize.pkl")
    bc_record = {**record, "timesteps": 0, "train_seconds": 0.0, "bc_of": str(run_dir)}
    (folder / "config.yml").write_text(yaml.safe_dump(bc_record, sort_keys=False))
    return folder


def _num_timesteps(model_path: Path) -> int:
    """``num_timesteps`` stored in an SB3 model zip (the env steps it was trained for)."""
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(model_path, device="cpu", load_data=True)
    return int(data["num_timesteps"])


def _table(group: str, methods, results, rows) -> str:
    """Markdown table of one group: budget, wall time, g and rollout success per method."""
    count = len({r["scenario"] for r in rows if r["group"] == group})
    rolled = any("n_rollouts" in results[m]["groups"].get(group, {}) for m in methods)
    header = "| Method | env steps | wall time | mean g | median g | scenes |"
    rule = "|---|---:|---:|---:|---:|---:|"
    if rolled:
        header += " rollout success |"
        rule += "---:|"
    lines = [f"**{group}** ({count} scenes)", "", header, rule]
    for method in methods:
        info, stats = results[method], results[method]["groups"].get(group)
        if stats is None:
            continue
        line = (
            f"| {info['label']} | {info['env_steps']} | {_duration(info['wall_seconds'])} | "
            f"{stats['mean_g']:.4f} | {stats['median_g']:.4f} | {stats['n']} |"
        )
        if rolled:
            if "n_rollouts" in stats:
                line += f" {stats['rollout_successes']}/{stats['n_rollouts']} |"
            else:
                line += " - |"
        lines.append(line)
    return "\n".join(lines)


def _duration(seconds: float) -> str:
    return f"{seconds:.1f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


def _curve_figure(path: Path, methods, results) -> str:
    """Training return (running mean) and validation return against env steps.

    Drawn on a :class:`matplotlib.figure.Figure` with an Agg canvas: pyplot and its global
    backend are left alone.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for method in methods:
        label = results[method]["label"]
        plot_curve(ax, results[method]["curve"], f"{label} (train)", f"{label} (validation)")
    ax.set_xlabel("env steps")
    ax.set_ylabel("episode return (-g)")
    ax.set_title("RL baselines: learning curves")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    return str(path)


def plot_curve(
    ax,
    curve: Mapping[str, list[float]],
    train_label: str,
    eval_label: str,
    *,
    max_window: int = 50,
    share: int = 5,
    eval_style: str = "o--",
    alpha: float | None = None,
) -> None:
    """Draw one run's :func:`learning_curve` on a matplotlib axes.

    The training returns as a running mean over ``min(max_window, len // share)`` episodes
    (at least 1), the validation means as ``eval_style`` markers in the same colour.
    """
    color = None
    if curve["train_steps"]:
        y = np.asarray(curve["train_return"])
        window = max(1, min(max_window, len(y) // share))
        smooth = np.convolve(y, np.ones(window) / window, mode="valid")
        x = curve["train_steps"][window - 1 :]
        (line,) = ax.plot(x, smooth, alpha=alpha, label=train_label)
        color = line.get_color()
    if curve["eval_steps"]:
        ax.plot(
            curve["eval_steps"], curve["eval_return"], eval_style, color=color, label=eval_label
        )
