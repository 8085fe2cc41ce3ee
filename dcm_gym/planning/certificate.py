"""Exact test of ``g(V) = 0`` (38) without checking the hull points one by one.

For waypoint i with stance s, a CoM point q is feasible when it is within reach of every
contact of s and its wrench ``w = [m (q - v_i) / b^2 - m g; 0]`` of (37), moved about q, lies in
the stance's wrench polytope ``{A w <= b, E w = e}``. For a fixed v_i that wrench is *affine* in
q: the torque ``q x f = q x (m (q - v_i)/b^2 + m g e_z) = (m/b^2) v_i x q + m g q x e_z`` has no
quadratic term. Every polytope row is therefore an affine function of q, and with
``q = lambda @ P`` (``P = [V; xi_f; x_s]``, Algorithm 1) an affine function of the coefficients
``lambda``, which range over the bounded simplex

    ``Lambda_i = {lambda : lower_i <= lambda <= upper_i, sum(lambda) = 1}``

whose vertices are exactly the points ``O_i`` of Algorithm 1. The largest value of a row over
all of ``Q_i`` is thus a linear program over ``Lambda_i``, solved exactly by the greedy fill
(start at ``lower_i``, give the remaining mass to the largest coefficients first, up to
``upper_i``). One sort per row replaces the test of every point: ``rows x (n + 2)`` numbers
instead of ``#Q_i x rows``.

Reach limits are not convex in q (the lower limit keeps q outside a ball), so they are still
checked on the points themselves, which costs one distance per point and contact.

``waypoint_margins`` returns, per waypoint, the worst normalized violation: ``<= 0`` exactly
when every point of ``Q_i`` passes (up to :data:`SAFETY`), so ``certify(V)`` is ``g(V) == 0``. The
margins are continuous in V, unlike the feasible fractions of (38), which makes them a useful
signal for an optimizer or a policy.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np

from dcm_gym._validation import as_float_array, short
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning.costmodel.prune import greedy_support as _support

__all__ = ["FeasibilityCertificate", "bounded_simplex_support", "certificate_for"]

#: Margin below the tolerance a row's support must keep to count as certified: covers the
#: rounding difference between ``lambda @ (P @ G)`` here and ``(lambda @ P) @ G`` in the cost.
SAFETY = 1e-9


def bounded_simplex_support(c: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """``max c @ lambda`` over ``{lower <= lambda <= upper, sum(lambda) = 1}`` for many c.

    Greedy fill: start from ``lower`` and hand the remaining mass ``1 - sum(lower)`` to the
    entries of largest ``c`` first, each up to ``upper - lower``. This is optimal because the
    set is a box cut by one hyperplane with all-ones normal (an exchange argument).

    Args:
        c: cost vectors, (..., k).
        lower: lower bounds, broadcastable to ``c``, with ``sum(lower) <= 1``.
        upper: upper bounds, broadcastable to ``c``, ``upper >= lower``, ``sum(upper) >= 1``.

    Returns:
        The maxima, shape ``c.shape[:-1]``.

    Raises:
        InvalidArgumentError: bounds that do not broadcast to c, or an empty set.
    """
    c = np.asarray(c, dtype=np.float64)
    try:
        lower = np.broadcast_to(np.asarray(lower, dtype=np.float64), c.shape)
        upper = np.broadcast_to(np.asarray(upper, dtype=np.float64), c.shape)
    except ValueError as error:
        raise InvalidArgumentError(
            f"lower, upper: must broadcast to c's shape {c.shape} ({error})"
        ) from None
    slack = 1.0 - lower.sum(axis=-1, keepdims=True)
    if c.size and (
        np.any(slack < -1e-12)
        or np.any(upper.sum(axis=-1) < 1.0 - 1e-12)
        or np.any(upper < lower - 1e-15)
    ):
        raise InvalidArgumentError("lower, upper: a bounded simplex is empty")
    return _support(c, lower, np.maximum(upper - lower, 0.0), np.maximum(slack, 0.0))


class _RowTable(NamedTuple):
    """Wrench rows of some stance groups: each row's bounded simplex and its waypoint."""

    lower: np.ndarray  # (rows, n + 2) lower coefficient bounds
    capacity: np.ndarray  # (rows, n + 2) upper - lower
    slack: np.ndarray  # (rows, 1) the mass left after the lower bounds
    starts: np.ndarray  # first row of each waypoint's run
    waypoints: np.ndarray  # the waypoint of each run
    group: np.ndarray  # (rows,) the run of each row


class FeasibilityCertificate:
    """Exact ``g(V) == 0`` test and continuous per-waypoint margins for one cost model.

    Args:
        model: a :class:`dcm_gym.planning.CostModel` with ``points="algorithm1"`` and
            ``backend="batch"`` (the default model of a scenario).

    Stances without a wrench polytope (more than three bounded-force contacts) are tested
    point by point through the model's own check, so the answer stays exact.

    Raises:
        InvalidArgumentError: the model uses another point set or backend.
    """

    def __init__(self, model) -> None:
        if model.points != "algorithm1" or model.backend != "batch":
            raise InvalidArgumentError(
                "model: the certificate needs a CostModel(points='algorithm1', backend='batch'), "
                f"got points={model.points!r}, backend={model.backend!r}"
            )
        self.model = model
        self.n = model.n
        self.limit = model.feasibility.absolute_tolerance / model.robot.weight
        self.safety = SAFETY  # added to every margin (see waypoint_margins)
        # the model's stance groups (its StanceGroup layout), each with its wrench rows
        self._groups = []
        row_owner = []
        for group in model.stance_groups:
            data = group.fused
            if data is None:  # no polytope: reach rows only here, wrench point by point
                table = None
            else:
                parts = [data.Ab] if data.b.size else []
                table = (parts, data.E, data.e)
            owner = None
            if table is not None:
                width = sum(Ab.shape[1] for Ab in table[0]) + 2 * table[2].size
                owner = np.repeat(group.waypoints, width)
            row_owner.append(owner)
            self._groups.append((group, table))

        # every wrench row of every waypoint, in group order: its bounded simplex Lambda_i
        self._row_owner = row_owner  # per group with a polytope: the waypoint of each row
        self._rows = {}  # _RowTable per tuple of group indices, made on first use
        self._all_groups = tuple(range(len(self._groups)))
        self._group_of_waypoint = np.zeros(self.n, dtype=np.intp)
        for index, (group, _) in enumerate(self._groups):
            self._group_of_waypoint[group.waypoints] = index

    def waypoint_margins(self, V) -> np.ndarray:
        """Worst normalized violation per waypoint, (n,): ``<= 0`` iff all of ``Q_i`` passes.

        The wrench part is the largest polytope row over ``Q_i`` minus the tolerance, in units
        of the robot's weight (the rows' scale); the reach part is the largest distance outside
        ``[low, high]`` over points and contacts, in m. The larger of the two, plus
        :data:`SAFETY`, is returned. For a stance without a polytope the wrench part is tested
        point by point with the model's own check: no term when every point passes, ``1.0``
        otherwise.

        Args:
            V: VRP waypoints (n, 3), m.

        Raises:
            ShapeError, NonFiniteError: bad V.
        """
        return self.waypoint_margins_many(self.model.validate(V)[None])[0]

    def waypoint_margins_many(self, Vs) -> np.ndarray:
        """:meth:`waypoint_margins` of k waypoint sets at once, (k, n).

        The same computation with a leading batch axis (one pass over the stance groups for
        all k sets): what a line search along a segment of V needs per round.

        Args:
            Vs: k VRP waypoint sets (k, n, 3), m.

        Raises:
            ShapeError, NonFiniteError: bad Vs.
        """
        Vs = as_float_array("Vs", Vs, (None, self.n, 3))
        return self._margins(Vs, self._all_groups)

    def stance_margins_many(self, Vs, waypoints) -> np.ndarray:
        """The margins of some waypoints only, for k waypoint sets, (k, len(waypoints)).

        Only the stance groups holding these waypoints are evaluated; each value is the one
        :meth:`waypoint_margins_many` gives (the same operations on the same arrays), so a
        positive value proves the set uncertified. A line search that moves only where some
        waypoints are unproven uses it, and certifies its result with every waypoint.

        Args:
            Vs: k VRP waypoint sets (k, n, 3), m.
            waypoints: waypoint indices in ``[0, n)``.

        Raises:
            ShapeError, NonFiniteError: bad Vs.
            InvalidArgumentError: an index outside ``[0, n)`` or none at all.
        """
        Vs = as_float_array("Vs", Vs, (None, self.n, 3))
        chosen = np.asarray(waypoints)
        if (
            chosen.ndim != 1
            or chosen.size == 0
            or not np.issubdtype(chosen.dtype, np.integer)
            or chosen.min() < 0
            or chosen.max() >= self.n
        ):
            raise InvalidArgumentError(
                f"waypoints: expected a non-empty 1-d array of indices in [0, {self.n}), "
                f"got {short(waypoints)}"
            )
        groups = tuple(sorted(set(self._group_of_waypoint[chosen].tolist())))
        return self._margins(Vs, groups)[:, chosen]

    def stance_closure(self, waypoints) -> np.ndarray:
        """Every waypoint of the stance groups that hold these waypoints, sorted.

        :meth:`stance_margins_many` evaluates whole groups, so margins of a closed set and of
        its complement split the work of :meth:`waypoint_margins_many` without overlap.
        """
        chosen = np.asarray(waypoints, dtype=np.intp).reshape(-1)
        groups = tuple(sorted(set(self._group_of_waypoint[chosen].tolist())))
        return self._waypoints_of(groups).copy()

    def _margins(self, Vs: np.ndarray, groups: tuple[int, ...]) -> np.ndarray:
        """Margins (k, n) of the given stance groups' waypoints (the others are ``-inf``)."""
        model = self.model
        k = Vs.shape[0]
        Ps = np.concatenate([Vs, Vs[:, -1:], Vs[:, :1]], axis=1)  # P = [V; xi_f; x_s] each
        PTs = np.ascontiguousarray(np.swapaxes(Ps, 1, 2))  # (k, 3, n + 2)
        reach = np.full((k, self.n), -np.inf)
        wrench = np.full((k, self.n), -np.inf)
        # wrench of (37) at q = 0, e_x, e_y, e_z for each v_i: affine in q, (k, n, 4, 7),
        # formed once for the groups' waypoints (row by row, so a group's slice is what it
        # would get alone; the other waypoints' entries are left unset and never read)
        needed = self._waypoints_of(groups)
        basis = self._basis(k * needed.size)
        v = np.repeat(Vs[:, needed].reshape(-1, 3), 4, axis=0)
        w_all = np.empty((k, self.n, 4, 7))
        w_all[:, needed] = model.origin_wrenches(basis, basis - v).reshape(k, needed.size, 4, 7)
        coefficients: list[np.ndarray] = []
        offsets: list[np.ndarray] = []
        for index in groups:
            group, wrench_rows = self._groups[index]
            waypoints = group.waypoints
            _, _, below, above = self._reach_terms(group, PTs)
            reach[:, waypoints] = np.max(np.maximum(below, above), axis=1)  # (k, waypoints)
            if wrench_rows is None:
                stance = model.scenario.stances[group.stance]
                for j in range(k):
                    q, relative, owner = model.group_points(group, Ps[j])
                    ok = model.check(q, relative, stance, "qp")
                    failed = np.bincount(owner, weights=1.0 - ok, minlength=self.n)[waypoints]
                    wrench[j, waypoints] = np.where(failed > 0, 1.0, -np.inf)
                continue
            parts, E, e = wrench_rows
            w = w_all[:, waypoints]
            values = [w @ Ab for Ab in parts]
            if e.size:
                equality = w[..., :6] @ E - e
                values += [equality, -equality]
            if not values:
                continue
            table = np.concatenate(values, axis=3)  # (k, w, 4, r)
            G = table[:, :, 1:] - table[:, :, :1]  # row value q @ G + h with h = table[:, :, 0]
            # row value lambda @ C + h, lambda in Lambda_i: (k, w * r, n + 2) coefficients
            coefficients.append(np.einsum("jkd,jwdr->jwrk", Ps, G).reshape(k, -1, Ps.shape[1]))
            offsets.append(table[:, :, 0].reshape(k, -1))
        if coefficients:
            C = np.concatenate(coefficients, axis=1)  # (k, rows, n + 2)
            h = np.concatenate(offsets, axis=1)  # (k, rows)
            rows = self._row_table(groups)
            wrench[:, rows.waypoints] = self._worst_rows(C, h, rows) - self.limit
        return np.maximum(reach, wrench) + SAFETY

    def _reach_terms(self, group, PTs: np.ndarray) -> tuple[np.ndarray, ...]:
        """A group's hull points against its contacts' reach limits, for k waypoint sets.

        The points of all the group's waypoints at once (their O_i^T side by side), in
        component-major layout ``P^T @ O_i^T`` (the cost model's, no BLAS stalls).

        Returns:
            ``d`` (k, contacts, 3, sum M_i), point minus contact; ``dist_sq`` (k, contacts,
            sum M_i); ``below`` and ``above`` (k, contacts, waypoints): ``low`` minus the
            nearest point's distance and the farthest point's distance minus ``high``, per
            waypoint and contact (a waypoint is within reach where both are <= 0).
        """
        limits = group.reach
        vertices_T, starts = self._group_vertices(group)
        q = PTs @ vertices_T  # (k, 3, sum M_i)
        d = q[:, None, :, :] - limits.positions_T.T[None, :, :, None]
        dist_sq = np.einsum("kcdm,kcdm->kcm", d, d)
        near = np.sqrt(np.maximum(np.minimum.reduceat(dist_sq, starts, axis=2), 0.0))
        far = np.sqrt(np.maximum(np.maximum.reduceat(dist_sq, starts, axis=2), 0.0))
        return d, dist_sq, limits.low[:, None] - near, far - limits.high[:, None]

    def _waypoints_of(self, groups: tuple[int, ...]) -> np.ndarray:
        """The waypoints of these stance groups, sorted (made once per tuple)."""
        cache = self.__dict__.setdefault("_waypoints_of_groups", {})
        if groups not in cache:
            cache[groups] = np.flatnonzero(np.isin(self._group_of_waypoint, groups))
        return cache[groups]

    def _basis(self, count: int) -> np.ndarray:
        """``[0; e_x; e_y; e_z]`` stacked ``count`` times, (4 count, 3) (read only, cached)."""
        cache = self.__dict__.setdefault("_bases", {})
        if count not in cache:
            basis = np.tile(np.vstack([np.zeros(3), np.eye(3)]), (count, 1))
            basis.setflags(write=False)
            cache[count] = basis
        return cache[count]

    def _row_table(self, groups: tuple[int, ...]) -> _RowTable:
        """The wrench rows of these stance groups, in group order (made once per tuple)."""
        rows = self._rows.get(groups)
        if rows is None:
            owners = [self._row_owner[i] for i in groups if self._row_owner[i] is not None]
            owner = np.concatenate(owners) if owners else np.zeros(0, dtype=np.int64)
            lower = self.model.lower[owner]
            change = np.r_[True, owner[1:] != owner[:-1]] if owner.size else owner.astype(bool)
            rows = self._rows[groups] = _RowTable(
                lower=lower,
                capacity=np.maximum(self.model.upper[owner] - lower, 0.0),
                slack=np.maximum(1.0 - lower.sum(axis=1), 0.0)[:, None],
                starts=np.flatnonzero(change),
                waypoints=owner[change],
                group=np.cumsum(change) - 1,
            )
        return rows

    def _worst_rows(self, C: np.ndarray, h: np.ndarray, rows: _RowTable) -> np.ndarray:
        """Largest ``max over Lambda_i of lambda @ c_r + h_r`` over each waypoint's rows, (k, w).

        The exact support is a greedy fill (a sort per row); it is formed only for the rows
        that can attain their waypoint's largest value. Every row's value lies between two
        bounds formed without sorting, from ``base = c . lower`` and the leftover mass
        ``slack``: at most ``base + slack max(c)``, at least the value of one feasible point
        (as much of the leftover as fits on the largest coefficient, the rest on the
        smallest). A row whose upper bound is below the largest lower bound of its waypoint
        cannot be the largest; the others get the exact support. The result is the one of
        the exact support of every row.
        """
        return np.maximum.reduceat(self._row_values(C, h, rows), rows.starts, axis=1)

    def _row_values(self, C: np.ndarray, h: np.ndarray, rows: _RowTable) -> np.ndarray:
        """Each row's ``max over Lambda_i of lambda @ c_r + h_r``, (k, rows), or ``-inf``.

        The exact support of the rows that can attain their waypoint's largest value,
        ``-inf`` for the others (see :meth:`_worst_rows`, which reduces these per waypoint).
        """
        k, count, _ = C.shape
        slack = rows.slack[:, 0]  # (rows,)
        base = np.einsum("krn,rn->kr", C, rows.lower) + h
        top = C.argmax(axis=2)  # (k, rows)
        c_max = np.take_along_axis(C, top[..., None], axis=2)[..., 0]  # the value at top
        c_min = C.min(axis=2)
        on_top = np.minimum(slack, rows.capacity[np.arange(count), top])
        upper = base + slack * c_max
        below = base + on_top * c_max + (slack - on_top) * c_min
        best_low = np.maximum.reduceat(below, rows.starts, axis=1)[:, rows.group]  # (k, rows)
        jj, rr = np.nonzero(upper >= best_low - _SELECTION_TOLERANCE)
        values = np.full((k, count), -np.inf)
        values[jj, rr] = h[jj, rr] + _support(
            C[jj, rr], rows.lower[rr], rows.capacity[rr], rows.slack[rr]
        )
        return values

    def _group_vertices(self, group) -> tuple[np.ndarray, np.ndarray]:
        """``[O_i^T ...]`` (n + 2, sum M_i) of a group's waypoints and each one's first column.

        Built on first use (a model without Algorithm-1 vertices raises there, as before).
        """
        cache = self.__dict__.setdefault("_vertices_of_group", {})
        key = id(group)
        if key not in cache:
            blocks = [self.model.coefficient_vertices_T(int(i)) for i in group.waypoints]
            starts = np.cumsum([0] + [b.shape[1] for b in blocks[:-1]])
            cache[key] = (np.ascontiguousarray(np.hstack(blocks)), starts.astype(np.intp))
        return cache[key]

    def margins_and_gradient(self, V) -> tuple[np.ndarray, np.ndarray]:
        """The margins of :meth:`waypoint_margins` (n,) and their Jacobian (n, n, 3) in V.

        ``J[i, j]`` is the gradient of waypoint i's margin with respect to v_j, exact where
        the active row (or reach point) is unique and a subgradient where several tie; see
        :mod:`dcm_gym.planning.margin_gradient`.
        """
        from dcm_gym.planning.margin_gradient import margins_and_gradient

        return margins_and_gradient(self, V)

    def certify(self, V) -> bool:
        """True only if g(V) of (38) is exactly 0 (every hull point of every waypoint passes)."""
        return bool(np.all(self.waypoint_margins(V) <= 0.0))


#: Rows whose upper bound comes this close to the best lower bound of their waypoint get the
#: exact support too (far above the rounding of the bounds, which are O(1)).
_SELECTION_TOLERANCE = 1e-7

_CERTIFICATES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def certificate_for(model) -> FeasibilityCertificate:
    """The cached :class:`FeasibilityCertificate` of a cost model (built on first use)."""
    certificate = _CERTIFICATES.get(model)
    if certificate is None:
        certificate = FeasibilityCertificate(model)
        _CERTIFICATES[model] = certificate
    return certificate
