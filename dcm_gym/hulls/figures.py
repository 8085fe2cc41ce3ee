"""Figures of Section IV: hulls H_x and H_{x_2} (Figs. 5, 7) and the 2-D example (Fig. 6).

Rendered with matplotlib's Agg canvas (no global backend change, no display needed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

from dcm_gym._atomic import save_figure
from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.dcm import Trajectory, as_interpolation, time_constant, waypoint_matrices
from dcm_gym.dcm.examples import EXAMPLE_VRPS
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.hulls.algorithm1 import bounded_hull_points
from dcm_gym.hulls.bounds import com_coefficient_bounds
from dcm_gym.hulls.geometry import (
    affine_hull,
    com_waypoint_hull_points,
    hull_volume,
    points_in_hull,
    trajectory_hull_points,
)
from dcm_gym.hulls.vertices import bounded_hull_vertices

__all__ = ["DEFAULT_EXAMPLE", "PAPER_VOLUME_RATIO", "FIG6_EXAMPLE", "write_hull_figures"]

#: The paper's reported volume ratio H_{x_2} / H_x for its own (unpublished) example.
PAPER_VOLUME_RATIO = 0.168

#: The Fig. 2-style 3-step walk of :mod:`dcm_gym.dcm.examples` (7 VRPs in m, 0.75 s phases).
DEFAULT_EXAMPLE: dict = {
    "V": EXAMPLE_VRPS.tolist(),
    "durations": 0.75,
    "order": 5,
    "delta_z": 0.9,
    "t_min": 0.1,
    "t_max": 10.0,
}

#: Fig. 6: a triangle (N = 3) whose bounded hull is a pentagon (M = 5).
FIG6_EXAMPLE: dict = {
    "P": [[0.0, 0.0], [1.0, 0.0], [0.45, 0.9]],
    "lower": [0.1, 0.1, 0.1],
    "upper": [0.8, 0.6, 0.6],
}


def _example(trajectory_example) -> dict:
    example = dict(DEFAULT_EXAMPLE)
    if trajectory_example is not None:
        if not isinstance(trajectory_example, dict):
            raise InvalidArgumentError(
                "trajectory_example: expected a dict with keys V (n, 3) and optionally xi_f, "
                "x_s, durations, order, b, delta_z, t_min, t_max"
            )
        unknown = set(trajectory_example) - set(DEFAULT_EXAMPLE) - {"xi_f", "x_s", "b"}
        if unknown:
            raise InvalidArgumentError(f"trajectory_example: unknown keys {sorted(unknown)}")
        example.update(trajectory_example)
    V = as_float_array("trajectory_example['V']", example["V"], (None, 3))
    if V.shape[0] < 3:
        raise InvalidArgumentError("trajectory_example['V']: need at least 3 waypoints")
    n = V.shape[0]
    durations = np.broadcast_to(
        as_float_array("trajectory_example['durations']", example["durations"]), (n - 1,)
    ).copy()
    b = example.get("b")
    b = time_constant(example["delta_z"]) if b is None else positive_scalar("b", b)
    return {
        "V": V,
        "xi_f": as_float_array("xi_f", example.get("xi_f", V[-1]), (3,)),
        "x_s": as_float_array("x_s", example.get("x_s", V[0]), (3,)),
        "durations": durations,
        "interp": as_interpolation(example["order"]),
        "b": b,
        "t_min": positive_scalar("t_min", example["t_min"]),
        "t_max": positive_scalar("t_max", example["t_max"]),
    }


def _draw_hull(ax, points: np.ndarray, color: str, alpha: float, label: str) -> None:
    """Translucent facets of a 3-D hull (or a scatter when it is degenerate)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if hull_volume(points) > 0.0:
        hull = ConvexHull(points)
        faces = Poly3DCollection(
            points[hull.simplices], facecolor=color, edgecolor=color, linewidths=0.2, alpha=alpha
        )
        ax.add_collection3d(faces)
        ax.plot([], [], color=color, lw=6, alpha=0.5, label=label)
    else:
        ax.scatter(*points.T, color=color, s=8, label=label)


def _set_axes_3d(ax, points: np.ndarray) -> None:
    """Axis limits from the data; z is stretched to a third of the plot when the set is flat."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    span = np.maximum(hi - lo, 1e-3)
    pad = 0.05 * span
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    ax.set_zlim(lo[2] - pad[2], hi[2] + pad[2])
    longest = float(span.max())
    ax.set_box_aspect(tuple(max(float(value), longest / 3.0) for value in span))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def _random_waypoints(example: dict, index: int, count: int, seed: int = 0) -> np.ndarray:
    """CoM waypoint ``index`` for random log-uniform durations in [t_min, t_max]."""
    rng = np.random.default_rng(seed)
    n = example["V"].shape[0]
    stacked = np.vstack([example["V"], example["xi_f"], example["x_s"]])
    logs = rng.uniform(np.log(example["t_min"]), np.log(example["t_max"]), size=(count, n - 1))
    return np.array(
        [
            (waypoint_matrices(np.exp(row), example["b"], example["interp"])[1] @ stacked)[index]
            for row in logs
        ]
    )


def _relative_volume(inner: np.ndarray, outer: np.ndarray) -> float:
    """Volume ratio inner / outer, measured in the outer hull's affine hull (flat hulls: areas)."""
    origin, basis = affine_hull(outer)
    if basis.shape[1] == 0:
        return 1.0
    outer_volume = hull_volume((outer - origin) @ basis)
    if outer_volume <= 0.0:  # pragma: no cover - the affine hull is full-dimensional
        return 1.0
    return hull_volume((inner - origin) @ basis) / outer_volume


def _trajectory_figure(example: dict, path: Path) -> dict:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    V, xi_f, x_s = example["V"], example["xi_f"], example["x_s"]
    n = V.shape[0]
    lower, upper = com_coefficient_bounds(
        n, example["b"], example["interp"], example["t_min"], example["t_max"]
    )
    hull_points = com_waypoint_hull_points(V, xi_f, x_s, lower, upper)
    stacked = np.vstack([V, xi_f, x_s])
    vertices = bounded_hull_vertices(stacked, lower[1], upper[1])
    H_x = trajectory_hull_points(V, xi_f, x_s)
    trajectory = Trajectory(V, xi_f, x_s, example["durations"], example["b"], example["interp"])
    times = np.linspace(0.0, trajectory.duration, 400)
    com = trajectory.sample(times).com
    sampled = _random_waypoints(example, 1, 300)

    figure = Figure(figsize=(12, 5.5), constrained_layout=True)
    FigureCanvasAgg(figure)
    left = figure.add_subplot(1, 2, 1, projection="3d")
    _draw_hull(left, H_x, "tab:blue", 0.15, "H_x (29)")
    left.plot(*com.T, color="k", lw=1.5, label="CoM trajectory")
    left.scatter(*V.T, color="tab:red", s=25, label="VRP waypoints v_i")
    left.scatter(*trajectory.com_waypoints.T, color="k", s=15, label="CoM waypoints x_i")
    left.set_title(f"Trajectory hull H_x ({n} waypoints, phases {example['durations'][0]:g} s)")
    left.legend(loc="upper left", fontsize=7)
    _set_axes_3d(left, H_x)

    right = figure.add_subplot(1, 2, 2, projection="3d")
    _draw_hull(right, H_x, "tab:blue", 0.05, "H_x (29)")
    _draw_hull(right, vertices, "tab:orange", 0.45, "bounded hull H_x2")
    right.scatter(*sampled.T, color="k", s=3, label="x_2 for random durations")
    right.scatter(*V.T, color="tab:red", s=25, label="VRP waypoints v_i")
    right.set_title(
        f"Bounded hull of CoM waypoint 2 (T in [{example['t_min']:g}, {example['t_max']:g}] s)"
    )
    right.legend(loc="upper left", fontsize=7)
    _set_axes_3d(right, H_x)
    save_figure(figure, path, dpi=120)

    volume_x = hull_volume(H_x)
    volume_2 = hull_volume(vertices)
    return {
        "volume_ratio": _relative_volume(vertices, H_x),
        "trajectory_hull_volume": volume_x,
        "waypoint2_hull_volume": volume_2,
        "waypoint2_algorithm1_points": int(len(hull_points[1])),
        "waypoint2_vertices": int(len(vertices)),
        "waypoint2_samples_inside": bool(np.all(points_in_hull(sampled, vertices, tol=1e-9))),
        "waypoint_hull_volumes": [hull_volume(points) for points in hull_points],
    }


def _fig6(path: Path) -> dict:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    P = np.asarray(FIG6_EXAMPLE["P"], dtype=float)
    lower = np.asarray(FIG6_EXAMPLE["lower"], dtype=float)
    upper = np.asarray(FIG6_EXAMPLE["upper"], dtype=float)
    Q = bounded_hull_points(P, lower, upper)
    vertices = bounded_hull_vertices(P, lower, upper)
    rng = np.random.default_rng(0)
    weights = rng.dirichlet(np.ones(3), size=4000)
    ok = np.all((weights >= lower) & (weights <= upper), axis=1)
    samples = weights[ok] @ P

    figure = Figure(figsize=(5.5, 5), constrained_layout=True)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot(1, 1, 1)
    triangle = np.vstack([P, P[:1]])
    ax.plot(*triangle.T, color="tab:blue", lw=1.5, label="Conv(P), N = 3")
    ax.scatter(*P.T, color="tab:blue", s=30)
    for i, p in enumerate(P, start=1):
        ax.annotate(f"p{i}", p, textcoords="offset points", xytext=(5, 5))
    polygon = vertices[ConvexHull(vertices).vertices]
    polygon = np.vstack([polygon, polygon[:1]])
    ax.fill(*polygon.T, color="tab:orange", alpha=0.35, label=f"P_A, M = {len(vertices)}")
    ax.scatter(*Q.T, color="tab:orange", edgecolor="k", s=40, zorder=3, label="Q (Algorithm 1)")
    ax.scatter(*samples.T, color="k", s=1, alpha=0.3, label="bounded convex combinations")
    bounds = ", ".join(
        f"a{i + 1} ∈ [{lo:g}, {hi:g}]" for i, (lo, hi) in enumerate(zip(lower, upper, strict=True))
    )
    ax.set_title(f"Bounded convex hull (Fig. 6): {bounds}", fontsize=8)
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=7)
    save_figure(figure, path, dpi=120)
    return {"fig6_points": int(len(Q)), "fig6_vertices": int(len(vertices))}


def write_hull_figures(out_dir: Path, trajectory_example: dict | None = None) -> dict:
    """Write the Section IV figures and return their summary numbers.

    - ``hull_trajectory_vs_waypoint2.png`` (Figs. 5 and 7): the CoM trajectory hull H_x of
      eq. (29) and the bounded hull H_{x_2} of the second CoM waypoint, with x_2 for random
      durations in the box (all inside).
    - ``hull_fig6_2d.png`` (Fig. 6): a triangle and its 5-vertex bounded hull.

    Args:
        out_dir: directory for the PNG files (created if missing).
        trajectory_example: overrides of :data:`DEFAULT_EXAMPLE`: ``V`` (n, 3) in m, and
            optionally ``xi_f``, ``x_s`` (default v_n and v_1, as in the paper), ``durations``
            (s, scalar or (n - 1,)), ``order`` (smoothstep), ``b`` or ``delta_z`` (m),
            ``t_min``, ``t_max`` (s).

    Returns:
        Dict with ``volume_ratio`` (volume of H_{x_2} / volume of H_x, measured in the affine
            hull of H_x, so areas for a flat example),
        the volumes, point counts, ``paper_volume_ratio`` (0.168, for the paper's own
        example, not comparable number for number), ``fig_trajectory`` and ``fig_2d`` paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    example = _example(trajectory_example)
    fig_trajectory = out / "hull_trajectory_vs_waypoint2.png"
    fig_2d = out / "hull_fig6_2d.png"
    summary = _trajectory_figure(example, fig_trajectory)
    summary.update(_fig6(fig_2d))
    summary.update(
        {
            "paper_volume_ratio": PAPER_VOLUME_RATIO,
            "note": "the paper's 16.8% is for its own TORO example; this is our 3-step walk",
            "fig_trajectory": fig_trajectory,
            "fig_2d": fig_2d,
        }
    )
    return summary
