"""3-D figures of scenarios: contacts with normals, obstacles, VRP waypoints (paper Figs. 9-10).

The drawing functions take a matplotlib 3-D axes so that the environment's ``render`` can reuse
them on its own figure; :func:`plot_scenario` makes a complete figure. New figures are
:class:`matplotlib.figure.Figure` objects with an Agg canvas, not pyplot figures: nothing here
touches pyplot or its global backend, a figure is freed with its last reference (no
``plt.close``), ``fig.savefig`` writes it and Jupyter displays it; to show one in a window, draw
into axes of a pyplot figure (``ax=``). This module imports matplotlib only inside its
functions.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "draw_contacts",
    "draw_obstacles",
    "draw_waypoints",
    "draw_hull_points",
    "set_equal_aspect",
    "plot_scenario",
    "plot_cost_history",
]

_KIND_COLORS = {"foot": "tab:blue", "hand": "tab:orange"}


def draw_contacts(ax, scenario, *, normal_length: float = 0.15, labels: bool = True) -> None:
    """Draw every contact as its rectangle (or a dot) with its surface normal as an arrow.

    Args:
        ax: matplotlib 3-D axes.
        scenario: the scenario (``.contacts``).
        normal_length: arrow length, m.
        labels: write the contact names beside them.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    for name, contact in scenario.contacts.items():
        color = _KIND_COLORS.get(contact.kind, "tab:gray")
        corners = np.asarray(contact.corners)
        if corners.shape[0] >= 3:
            ax.add_collection3d(
                Poly3DCollection([corners], facecolor=color, edgecolor="k", alpha=0.45)
            )
        else:
            ax.scatter(*corners.T, color=color, s=20)
        p = np.asarray(contact.position)
        n = np.asarray(contact.normal) * normal_length
        ax.quiver(p[0], p[1], p[2], n[0], n[1], n[2], color=color, linewidth=1.5)
        if labels:
            ax.text(p[0], p[1], p[2] + 0.03, name, fontsize=8)


def draw_obstacles(ax, scenario, *, color: str = "0.6") -> None:
    """Draw the scenario's obstacles (hemispheres, spheres, boxes) as light surfaces."""
    for obstacle in scenario.obstacles:
        center = np.asarray(obstacle["center"], dtype=float)
        if obstacle["type"] in ("hemisphere", "sphere"):
            r = float(obstacle["radius"])
            top = np.pi / 2 if obstacle["type"] == "hemisphere" else np.pi
            u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, top, 10))
            x = center[0] + r * np.cos(u) * np.sin(v)
            y = center[1] + r * np.sin(u) * np.sin(v)
            z = center[2] + r * np.cos(v)
            ax.plot_surface(x, y, z, color=color, alpha=0.35, linewidth=0)
        else:
            h = np.asarray(obstacle["half_extents"], dtype=float)
            signs = np.array(
                [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float
            )
            corners = center + signs * h
            for a in range(8):
                for b in range(a + 1, 8):
                    if np.sum(signs[a] != signs[b]) == 1:
                        ax.plot(*np.stack([corners[a], corners[b]]).T, color=color, lw=0.8)


def draw_waypoints(ax, V, *, color: str = "tab:red", label: str = "V", marker: str = "o") -> None:
    """Draw VRP waypoints V (n, 3) as markers joined in order, numbered from 1."""
    V = np.asarray(V, dtype=float)
    ax.plot(*V.T, color=color, marker=marker, markersize=5, linewidth=1.2, label=label)
    seen: dict[tuple, int] = {}
    for i, v in enumerate(V):
        key = tuple(np.round(v, 4))
        offset = 0.02 * seen.get(key, 0)
        seen[key] = seen.get(key, 0) + 1
        ax.text(v[0], v[1], v[2] + 0.02 + offset, f"{i + 1}", color=color, fontsize=7)


def draw_hull_points(ax, points, *, color: str = "tab:green", size: float = 2.0) -> None:
    """Scatter hull points (a list of (M_i, 3) arrays or one (M, 3) array)."""
    if isinstance(points, list | tuple):
        points = np.vstack(points) if points else np.zeros((0, 3))
    points = np.asarray(points, dtype=float)
    if points.size:
        ax.scatter(*points.T, color=color, s=size, alpha=0.3, depthshade=False)


def set_equal_aspect(ax, points) -> None:
    """Equal scaling on all three axes around the given points (k, 3)."""
    points = np.asarray(points, dtype=float)
    low, high = points.min(axis=0), points.max(axis=0)
    center = 0.5 * (low + high)
    radius = 0.5 * float(np.max(high - low)) + 0.05
    ax.set_xlim(center[0] - radius, center[0] + radius)
    ax.set_ylim(center[1] - radius, center[1] + radius)
    ax.set_zlim(max(center[2] - radius, min(0.0, low[2])), center[2] + radius)
    ax.set_box_aspect((1, 1, 1))


def _obstacle_extent(obstacle: dict) -> np.ndarray:
    """Two opposite corners of an obstacle's bounding box, (2, 3)."""
    center = np.asarray(obstacle["center"], dtype=float)
    if "radius" in obstacle:
        half = np.full(3, float(obstacle["radius"]))
    else:
        half = np.asarray(obstacle["half_extents"], dtype=float)
    return np.stack([center - half, center + half])


def plot_scenario(
    scenario,
    waypoints: dict | None = None,
    *,
    hull_points=None,
    title: str | None = None,
    ax=None,
    elev: float = 20.0,
    azim: float | None = None,
):
    """A Fig. 9/10-style figure: contacts with normals, obstacles and VRP waypoint sets.

    Args:
        scenario: the scenario.
        waypoints: label -> V (n, 3), for example ``{"V_ini": V0, "V_opt": V}``.
        hull_points: optional points to scatter (the waypoint hulls' Algorithm-1 points).
        title: figure title; default the scenario name.
        ax: existing 3-D axes to draw into; default a new (non-pyplot) Figure.
        elev: camera elevation, deg.
        azim: camera azimuth, deg; default -60, or 60 when wall contacts face +y (so that the
            camera looks from the free side, not through the wall).

    Returns:
        ``(figure, axes)``.
    """
    if ax is None:
        fig = _new_figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    else:
        fig = ax.figure
    draw_obstacles(ax, scenario)
    draw_contacts(ax, scenario)
    colors = ["tab:red", "tab:purple", "tab:green", "tab:brown"]
    extent = [np.asarray(c.corners) for c in scenario.contacts.values()]
    extent += [_obstacle_extent(o) for o in scenario.obstacles]
    for k, (label, V) in enumerate((waypoints or {}).items()):
        draw_waypoints(ax, V, color=colors[k % len(colors)], label=label)
        extent.append(np.asarray(V, dtype=float))
    if hull_points is not None:
        draw_hull_points(ax, hull_points)
    set_equal_aspect(ax, np.vstack(extent))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    if azim is None:
        walls = [c.normal for c in scenario.contacts.values() if abs(c.normal[2]) < 0.5]
        azim = 60.0 if walls and float(np.sum(walls, axis=0)[1]) > 0 else -60.0
    ax.view_init(elev=elev, azim=azim)
    stances = "  ".join(
        f"σ{k + 1}={{{','.join(names)}}}" for k, names in enumerate(scenario.stance_names)
    )
    ax.set_title((title or scenario.name) + "\n" + stances, fontsize=9)
    if waypoints:
        ax.legend(loc="upper left", fontsize=8)
    return fig, ax


def plot_cost_history(histories: dict, *, ax=None, paper: tuple[float, float] | None = None):
    """Best g(V) so far per iteration for each optimizer run.

    Args:
        histories: label -> history array (iterations + 1,).
        ax: existing axes; default a new (non-pyplot) Figure.
        paper: optional ``(initial, final)`` of the paper to draw as dashed lines.

    Returns:
        ``(figure, axes)``.
    """
    if ax is None:
        fig = _new_figure(figsize=(6, 3.5))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    for label, history in histories.items():
        ax.step(np.arange(len(history)), history, where="post", label=label)
    if paper is not None:
        ax.axhline(paper[0], color="0.5", linestyle=":", label=f"paper g(V_ini) = {paper[0]}")
        ax.axhline(paper[1], color="0.3", linestyle="--", label=f"paper g(V_opt) = {paper[1]}")
    ax.set_xlabel("iteration")
    ax.set_ylabel("g(V), eq. (38)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig, ax


def _new_figure(figsize: tuple[float, float]):
    """A :class:`matplotlib.figure.Figure` on an Agg canvas (pyplot left alone)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig
