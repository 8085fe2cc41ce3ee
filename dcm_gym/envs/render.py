"""Rendering of the VRP placement environment (matplotlib).

``rgb_array`` frames are drawn off-screen on an Agg canvas (no display needed, and the user's
pyplot backend is left alone). Two views of the scene, top (x-y) and side (x-z), in the world
frame: contact surfaces (feet as rectangles, hands as triangles), obstacles, the rest VRPs (36),
the current waypoints V coloured by their feasible fraction, and the outlines of the bounded
CoM waypoint hulls (Algorithm 1).
"""

from __future__ import annotations

import numpy as np

__all__ = ["PlacementRenderer"]

_SIZE_INCHES = (8.0, 4.0)
_DPI = 80


class PlacementRenderer:
    """Reusable figure drawing one frame per call (no display needed)."""

    def __init__(self) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self._figure = Figure(figsize=_SIZE_INCHES, dpi=_DPI)
        self._canvas = FigureCanvasAgg(self._figure)

    def draw(
        self,
        scenario,
        V: np.ndarray,
        rest: np.ndarray,
        fractions: np.ndarray,
        cost: float,
        hulls: list[np.ndarray] | None = None,
    ) -> np.ndarray:
        """Render one frame.

        Args:
            scenario: the current :class:`dcm_gym.scenarios.Scenario`.
            V: (n, 3) current VRP waypoints, m, world frame.
            rest: (n, 3) rest VRPs of the waypoints' stances, m.
            fractions: (n,) feasible fractions of (38).
            cost: g(V).
            hulls: the points ``Q_i`` (M_i, 3) of each CoM waypoint hull (Algorithm 1).

        Returns:
            (H, W, 3) uint8 RGB image.
        """
        figure = self._figure
        figure.clear()
        hulls = [] if hulls is None else hulls
        titles = (("x", "y", 0, 1, "top view"), ("x", "z", 0, 2, "side view"))
        for index, (xlabel, ylabel, a, b, title) in enumerate(titles):
            axes = figure.add_subplot(1, 2, index + 1)
            _draw_contacts(axes, scenario, a, b)
            _draw_obstacles(axes, scenario, a, b)
            for points in hulls:
                _draw_outline(axes, points[:, [a, b]])
            axes.plot(rest[:, a], rest[:, b], "x", color="0.4", label="rest VRPs")
            axes.plot(V[:, a], V[:, b], "-", color="0.6", linewidth=0.8)
            scatter = axes.scatter(
                V[:, a], V[:, b], c=fractions, cmap="RdYlGn", vmin=0.0, vmax=1.0, s=30, zorder=3
            )
            axes.set_xlabel(f"{xlabel} (m)")
            axes.set_ylabel(f"{ylabel} (m)")
            axes.set_title(title, fontsize=9)
            axes.set_aspect("equal", adjustable="datalim")
        figure.colorbar(scatter, ax=figure.axes, shrink=0.8, label="feasible fraction")
        figure.suptitle(f"{getattr(scenario, 'name', '')}: g(V) = {cost:.3f}", fontsize=10)
        self._canvas.draw()
        image = np.asarray(self._canvas.buffer_rgba())[:, :, :3]
        return np.ascontiguousarray(image, dtype=np.uint8)

    def close(self) -> None:
        """Drop the figure."""
        self._figure.clear()


def _draw_contacts(axes, scenario, a: int, b: int) -> None:
    seen: set[int] = set()
    for stance in scenario.stances:
        for contact in stance.contacts:
            if id(contact) in seen:
                continue
            seen.add(id(contact))
            hand = getattr(contact, "kind", "foot") == "hand"
            color = "tab:orange" if hand else "tab:blue"
            corners = np.asarray(getattr(contact, "corners", contact.position), dtype=float)
            corners = corners.reshape(-1, 3)
            if corners.shape[0] >= 3:
                polygon = corners[:, [a, b]]
                axes.fill(polygon[:, 0], polygon[:, 1], color=color, alpha=0.35)
            else:
                marker = "^" if hand else "s"
                axes.plot(corners[:, a], corners[:, b], marker, color=color)
            name = getattr(contact, "name", "")
            if name:
                axes.annotate(name, contact.position[[a, b]], fontsize=7, color=color)


def _draw_obstacles(axes, scenario, a: int, b: int) -> None:
    from matplotlib.patches import Circle, Rectangle, Wedge

    for obstacle in getattr(scenario, "obstacles", None) or []:
        if not isinstance(obstacle, dict):
            continue
        centre = np.asarray(obstacle.get("center", obstacle.get("centre", (0, 0, 0))), float)
        if "radius" in obstacle:
            radius = float(obstacle["radius"])
            if obstacle.get("type") == "hemisphere" and b == 2:
                patch = Wedge(centre[[a, b]], radius, 0.0, 180.0, color="0.5", alpha=0.3)
            else:
                patch = Circle(centre[[a, b]], radius, color="0.5", alpha=0.3)
            axes.add_patch(patch)
        elif "half_extents" in obstacle or "size" in obstacle:
            half = np.asarray(obstacle.get("half_extents", obstacle.get("size")), float)
            half = np.broadcast_to(half, (3,))
            corner = centre[[a, b]] - half[[a, b]]
            axes.add_patch(Rectangle(corner, 2 * half[a], 2 * half[b], color="0.5", alpha=0.3))


def _draw_outline(axes, points: np.ndarray) -> None:
    if points.shape[0] < 3:
        axes.plot(points[:, 0], points[:, 1], ".", color="tab:purple", markersize=3)
        return
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        axes.plot(points[:, 0], points[:, 1], "-", color="tab:purple", linewidth=0.6)
        return
    loop = points[np.append(hull.vertices, hull.vertices[0])]
    axes.plot(loop[:, 0], loop[:, 1], "-", color="tab:purple", linewidth=0.6, alpha=0.7)
