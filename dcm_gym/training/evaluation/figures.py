"""Figures of the comparison and the SB3 Monitor logs they read.

``g_bar.png`` (mean and median final g(V) of eq. (38) per method), ``g_vs_time.png``,
``training_curves.png`` (Monitor logs and the EvalCallback validation of the policy) and
``rollout_success.png``, and ``robust_success.png`` with robust rollouts
(:func:`~dcm_gym.training.evaluation.robust.robust_figure`). Drawn on
:class:`matplotlib.figure.Figure` objects with an Agg canvas: no pyplot, no global backend
change.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from dcm_gym._atomic import save_figure
from dcm_gym.training.evaluation.robust import robust_figure
from dcm_gym.training.evaluation.rollouts import _CAUSE_COLORS, ROLLOUT_CAUSES

__all__ = ["read_monitor_logs"]


def read_monitor_logs(folder: str | Path) -> list[dict[str, np.ndarray]]:
    """Read SB3 Monitor CSVs (``*.monitor.csv``) of a run: per file, arrays ``r``, ``l``, ``t``."""
    logs = []
    for path in sorted(Path(folder).glob("**/*.monitor.csv")):
        lines = path.read_text().splitlines()
        body = [line for line in lines if not line.startswith("#")]
        if len(body) < 2:
            continue
        reader = csv.DictReader(body)
        records = list(reader)
        if not records:
            continue
        logs.append(
            {
                key: np.array([float(r[key]) for r in records])
                for key in ("r", "l", "t")
                if key in records[0]
            }
        )
    return logs


def _figures(out: Path, rows, summary, policy) -> list[str]:
    """Write the comparison's figures into ``out``; returns their paths."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    written = []
    methods = list(summary)
    labels = [summary[m]["label"] for m in methods]

    figure = Figure(figsize=(7, 3.5), dpi=110)
    FigureCanvasAgg(figure)
    axes = figure.subplots()
    means = [summary[m]["mean_g"] for m in methods]
    medians = [summary[m]["median_g"] for m in methods]
    positions = np.arange(len(methods))
    axes.bar(positions, means, color="tab:blue", alpha=0.7, label="mean")
    axes.plot(positions, medians, "D", color="k", label="median")
    axes.set_xticks(positions, labels, rotation=15, fontsize=8)
    axes.set_ylabel("final g(V) (38)")
    axes.set_title(f"held-out scenarios (n = {summary[methods[0]]['n']})", fontsize=9)
    axes.legend(fontsize=8)
    figure.tight_layout()
    save_figure(figure, out / "g_bar.png")
    written.append(str(out / "g_bar.png"))

    figure = Figure(figsize=(6, 4), dpi=110)
    FigureCanvasAgg(figure)
    axes = figure.subplots()
    for index, method in enumerate(methods):
        points = [r for r in rows if r["method"] == method and r["group"] == "held_out"]
        color = f"C{index}"
        if points:
            axes.scatter(
                [max(r["seconds"], 1e-6) for r in points],
                [r["g"] for r in points],
                s=8,
                alpha=0.3,
                color=color,
            )
        axes.scatter(
            max(summary[method]["seconds_mean"], 1e-6),
            summary[method]["mean_g"],
            s=80,
            marker="*",
            color=color,
            edgecolor="k",
            label=summary[method]["label"],
        )
    axes.set_xscale("log")
    axes.set_xlabel("wall time per scenario (s)")
    axes.set_ylabel("final g(V)")
    axes.legend(fontsize=7)
    figure.tight_layout()
    save_figure(figure, out / "g_vs_time.png")
    written.append(str(out / "g_vs_time.png"))

    if policy is not None:
        logs = read_monitor_logs(policy.path)
        found = [
            f
            for f in (
                Path(policy.path) / "evaluations.npz",
                Path(policy.path) / "eval" / "evaluations.npz",
            )
            if f.is_file()
        ]  # an exported policy folder, or a training run folder
        validation = np.load(found[0]) if found else None
        if logs or validation is not None:
            figure = Figure(figsize=(10 if validation is not None else 6, 3.5), dpi=110)
            FigureCanvasAgg(figure)
            panels = figure.subplots(1, 2 if validation is not None else 1, squeeze=False)[0]
            axes = panels[0]
            for index, log in enumerate(logs):
                steps = np.cumsum(log["l"])
                window = max(1, min(50, len(log["r"]) // 10))
                smooth = np.convolve(log["r"], np.ones(window) / window, mode="valid")
                axes.plot(steps[window - 1 :], smooth, color=f"C{index}", linewidth=0.8)
            axes.set_xlabel("environment steps (per training env)")
            axes.set_ylabel("episode return (sum of -g)")
            axes.set_title(f"training curves ({len(logs)} Monitor logs)", fontsize=9)
            if validation is not None:
                axes = panels[1]
                mean_g = -validation["results"].mean(axis=1)
                axes.plot(validation["timesteps"], mean_g, "o-", color="C3", markersize=3)
                selected = policy.record.get("selected_checkpoint")
                if selected is not None and selected in set(validation["timesteps"].tolist()):
                    at = int(np.flatnonzero(validation["timesteps"] == selected)[0])
                    axes.plot([selected], [mean_g[at]], "k*", markersize=10, label="shipped")
                    axes.legend(fontsize=7)
                axes.set_xlabel("environment steps (0: after pretraining)")
                axes.set_ylabel("mean g, deterministic")
                axes.set_title("EvalCallback on validation scenarios", fontsize=9)
            figure.tight_layout()
            save_figure(figure, out / "training_curves.png")
            written.append(str(out / "training_curves.png"))

    if any("n_rollouts" in stats for stats in summary.values()):
        written.append(_rollout_figure(out, summary))
    robust = robust_figure(out, summary)
    if robust is not None:
        written.append(robust)
    return written


def _rollout_figure(out: Path, summary) -> str:
    """``rollout_success.png``: per method, the shares of successes and of each failure cause."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    methods = [m for m in summary if "n_rollouts" in summary[m]]
    causes = [c for c in ROLLOUT_CAUSES if any(summary[m]["causes"].get(c) for m in methods)]
    causes += sorted({c for m in methods for c in summary[m]["causes"]} - set(ROLLOUT_CAUSES))
    figure = Figure(figsize=(7, 3.5), dpi=110)
    FigureCanvasAgg(figure)
    axes = figure.subplots()
    positions = np.arange(len(methods))
    shares = np.array([summary[m]["rollout_success_rate"] for m in methods])
    axes.bar(positions, shares, color="tab:green", label="success")
    bottom = shares.copy()
    for index, cause in enumerate(causes):
        part = np.array(
            [summary[m]["causes"].get(cause, 0) / summary[m]["n_rollouts"] for m in methods]
        )
        color = _CAUSE_COLORS.get(cause, f"C{5 + index}")
        axes.bar(positions, part, bottom=bottom, color=color, label=cause)
        bottom += part
    for position, method in zip(positions, methods, strict=True):
        axes.text(position, 1.01, f"n = {summary[method]['n_rollouts']}", ha="center", fontsize=7)
    labels = [summary[m]["label"] for m in methods]
    axes.set_xticks(positions, labels, rotation=15, fontsize=8)
    axes.set_ylim(0.0, 1.1)
    axes.set_ylabel("share of rollouts")
    axes.set_title("PyBullet rollouts of each method's final waypoints", fontsize=9)
    axes.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    figure.tight_layout()
    save_figure(figure, out / "rollout_success.png")
    return str(out / "rollout_success.png")
