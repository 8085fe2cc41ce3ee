"""The point sets of g(V) (38): Algorithm-1 coefficient vertices, hull extreme points, samples.

For VRP waypoints V (n, 3), with the paper's boundary choice ``x_s = v_1`` and ``xi_f = v_n``,
the CoM waypoint x_i lies, for any phase durations in ``[t_min, t_max]^(n-1)``, in the bounded
hull ``H_{x_i} = Conv(Q_i)`` with ``Q_i = O_i @ [V; xi_f; x_s]`` (Algorithm 1), where the
coefficient-space vertices ``O_i = bounded_simplex_vertices(lower[i], upper[i])`` depend only on
the coefficient bounds of ``com_coefficient_bounds`` (n, b, interpolation, duration bounds).
:func:`coefficient_vertices` computes them once per bound set (a module memo), so the points
of an evaluation are one matrix product per waypoint.

Point sets (``points=`` of :class:`~dcm_gym.planning.costmodel.CostModel`):

- ``"algorithm1"`` (default): the paper's Q_i;
- ``"vertices"``: only the exact 3-D extreme points ``K_i`` of each hull, from
  ``bounded_hull_vertices`` (recomputed per evaluation, below 450 up to n = 25), and
  ``g_vert(V) = sum_i (1 - #F(K_i) / #K_i)``. Its value differs from (38) (another point set,
  another share), but its zero test means this. For a fixed stance and v_i the wrench (37),
  moved about q, is affine in q (``q x f = (m/b^2) v_i x q + m g q x e_z``, no quadratic term;
  see :mod:`dcm_gym.planning.certificate`), so the wrench polytope rows and the upper reach
  limits (balls) cut out a convex set of CoMs. Every extreme point feasible therefore makes
  every rows-and-upper-reach test pass on all of ``Conv(Q_i)``, in particular on every
  Algorithm-1 point; and ``K_i`` is a subset of ``Q_i``, so g = 0 on Q_i gives g_vert = 0.
  The one constraint that is not convex is the *lower* reach limit (the CoM must stay out of
  a ball around each contact): the two zero tests can only disagree when such a ball reaches
  into a hull between its extreme points (or, at the rounding level, for an extreme point
  exactly on a constraint boundary, computed once by each path). ``tests/test_cost_budget.py``
  checks both directions waypoint by waypoint on 13 generated and shipped scenes at 5
  perturbation scales (no disagreement occurred). It needs no Algorithm-1 enumeration, so it
  is the point set for scenes beyond the point budget (:mod:`~dcm_gym.planning.costmodel.budget`);
- ``"samples"``: uniform samples of each hull through a Delaunay split
  (:func:`uniform_hull_samples`), recomputed per evaluation with a fixed seed, the alternative
  the paper mentions and rejects for speed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["POINT_SETS", "coefficient_vertices", "uniform_hull_samples"]

POINT_SETS = ("algorithm1", "vertices", "samples")

_VERTEX_CACHE: dict[bytes, list[np.ndarray]] = {}
_VERTEX_CACHE_SIZE = 64


def coefficient_vertices(lower: np.ndarray, upper: np.ndarray) -> list[np.ndarray]:
    """``O_i^T`` (N, M_i), C-contiguous and read-only, per bound row (cached per bound set).

    Kept transposed, one copy: the batch path forms points as ``P^T @ O_i^T``; ``O_i`` is the
    view ``O_i^T.T``.
    """
    from dcm_gym.hulls import bounded_simplex_vertices

    key = lower.tobytes() + b"|" + upper.tobytes()
    vertices = _VERTEX_CACHE.get(key)
    if vertices is None:
        vertices = []
        for i in range(lower.shape[0]):
            o = np.ascontiguousarray(bounded_simplex_vertices(lower[i], upper[i]).T)
            o.setflags(write=False)
            vertices.append(o)
        if len(_VERTEX_CACHE) >= _VERTEX_CACHE_SIZE:
            _VERTEX_CACHE.pop(next(iter(_VERTEX_CACHE)))
        _VERTEX_CACHE[key] = vertices
    return vertices


def uniform_hull_samples(points: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` points drawn uniformly from Conv(points) (Delaunay split, volume-weighted).

    The hull's dimension is read from the singular values of the centred points (relative
    threshold :data:`_FLAT_RTOL`): a 3-D hull is split into tetrahedra, a flat one (all VRPs of
    a level walk at one height make flat CoM hulls) into triangles in its own plane, each
    drawn with probability proportional to its volume or area, then a uniform point in it. A
    line or point hull falls back to random convex combinations of the points, which lie in
    the hull but are not uniform.
    """
    from scipy.spatial import Delaunay, QhullError

    unique = np.unique(np.round(points, 12), axis=0)
    centre = unique.mean(axis=0)
    offsets = unique - centre
    singular, axes = np.linalg.svd(offsets, full_matrices=False)[1:]
    rank = int(np.sum(singular > _FLAT_RTOL * singular[0])) if singular[0] > 0.0 else 0
    if rank >= 2 and unique.shape[0] >= rank + 1:
        local = offsets @ axes[:rank].T  # coordinates in the hull's own span
        try:
            tri = Delaunay(local)
        except QhullError:
            tri = None
        if tri is not None:
            # Qhull's point at infinity (option Qz) may appear in a degenerate split
            simplices = tri.simplices[np.all(tri.simplices < unique.shape[0], axis=1)]
            corners = local[simplices]  # (s, rank + 1, rank)
            sizes = np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1]))
            if simplices.shape[0] and sizes.sum() > 0.0:
                chosen = rng.choice(simplices.shape[0], size=count, p=sizes / sizes.sum())
                bary = rng.dirichlet(np.ones(rank + 1), size=count)
                return np.einsum("kj,kjd->kd", bary, unique[simplices[chosen]])
    bary = rng.dirichlet(np.ones(unique.shape[0]), size=count)
    return bary @ unique


#: Singular values of a hull's centred points below this share of the largest count as zero
#: (:func:`uniform_hull_samples`): the hull is flat (or a line) in that direction.
_FLAT_RTOL = 1e-9
