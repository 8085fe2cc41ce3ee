"""Figures of VRP/DCM/CoM trajectories (like the paper's Figs. 2-4); matplotlib only.

Drawn on a :class:`matplotlib.figure.Figure` with an Agg canvas: no pyplot and no global
backend change (nothing here calls ``matplotlib.use``), no display needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dcm_gym._atomic import save_figure
from dcm_gym.dcm.trajectory import Trajectory

__all__ = ["plot_trajectory"]

_COLORS = {"vrp": "tab:red", "dcm": "tab:blue", "com": "tab:green"}
_LABELS = {"vrp": "VRP", "dcm": "DCM", "com": "CoM"}


def plot_trajectory(trajectory: Trajectory, path: Path | str, samples: int = 600) -> Path:
    """Write an xy view and time plots of VRP, DCM and CoM with their waypoints.

    Args:
        trajectory: the plan to draw.
        path: output image file (PNG recommended).
        samples: number of sample times.

    Returns:
        The written path.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    times = np.linspace(0.0, trajectory.duration, samples)
    s = trajectory.sample(times)
    fig = Figure(figsize=(13, 6.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(3, 2, width_ratios=(1.1, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    for key, label in (("vrp", "VRP v"), ("dcm", "DCM ξ"), ("com", "CoM x")):
        ax.plot(getattr(s, key)[:, 0], getattr(s, key)[:, 1], color=_COLORS[key], label=label)
    ax.plot(*trajectory.V[:, :2].T, "o", color=_COLORS["vrp"], mfc="none", label="v_i")
    ax.plot(*trajectory.dcm_waypoints[:, :2].T, "s", color=_COLORS["dcm"], mfc="none", label="ξ_i")
    ax.plot(*trajectory.com_waypoints[:, :2].T, "^", color=_COLORS["com"], mfc="none", label="x_i")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="top view", aspect="equal")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    for axis, name in enumerate("xyz"):
        sub = fig.add_subplot(grid[axis, 1])
        for key in ("vrp", "dcm", "com"):
            sub.plot(times, getattr(s, key)[:, axis], color=_COLORS[key], label=_LABELS[key])
        for start in trajectory.phase_start_times:
            sub.axvline(start, color="0.8", lw=0.8, zorder=0)
        sub.set_ylabel(f"{name} [m]")
        sub.grid(alpha=0.3)
        if axis == 0:
            sub.set_title("time plots (grey: waypoint times)")
            sub.legend(loc="best", fontsize=8, ncol=3)
    sub.set_xlabel("t [s]")
    return save_figure(fig, Path(path), dpi=110)
