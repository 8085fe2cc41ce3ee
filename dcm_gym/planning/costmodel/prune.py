"""The pruned batch engine of g(V) (38): whole hulls settled by exact supports, then per point.

For ``points="algorithm1"`` the ``"batch"`` backend prunes first. Each polytope row is an
affine function of the hull coefficients (the wrench (37) moved about q is affine in q, see
:mod:`dcm_gym.planning.certificate`), so its largest and smallest values over Q_i are linear
programs over the bounded simplex, solved exactly by a greedy fill (:func:`greedy_support`,
the certificate's supports); the hull's bounding box (six more supports) bounds the
CoM-to-contact distances. A row whose largest value is below the tolerance (by
:data:`SAFETY`, far above the rounding of the per-point values) holds at every point of Q_i; a
row whose smallest value is above it fails at every point; likewise for the reach limits. A
waypoint whose rows and limits are all settled counts #Q_i or 0 feasible points without forming
a point. For the others only the rows and limits left open are tested per point: the points
``P^T @ O_i^T`` in component-major layout (contiguous, cache-sized products that avoid the
OpenBLAS stalls of ``O_i @ P``), the reach test first, then the open rows on the points that
passed it. The decision of every point is the one of the fused test
(:func:`~dcm_gym.planning.costmodel.checks.fused_rows`: the same rows, tolerance and reach
limits; a row value is formed as ``G q + h``, the affine form, instead of from the wrench,
which can differ only in the last bits for a point exactly on a boundary), so g(V) is unchanged
(tests/test_cost_speed_exact.py compares it with the unpruned ``"polytope"`` path and piqp).
Stances without a polytope fall back to piqp per point.

:class:`PrunedCounts` holds the engine as methods of
:class:`~dcm_gym.planning.costmodel.CostModel`; the supports of k waypoint sets are formed in
one pass (``evaluate_many``).
"""

from __future__ import annotations

import numpy as np

from dcm_gym.planning.costmodel.checks import _CHUNK_ENTRIES

__all__ = ["SAFETY", "PrunedCounts", "greedy_support"]

#: Margin by which a support (largest or smallest row value over a hull, squared reach
#: distance over its bounding box) must clear the tolerance to settle a row for the whole hull;
#: far above the rounding of the per-point values (rows are in units of the weight, O(1)).
SAFETY = 1e-9

_CHUNK_POINTS = 1 << 14  # points per block of the pruned per-point test
#: Offset of the padding rows of :meth:`PrunedCounts._padded_groups`: far below every limit.
_PAD_OFFSET = 1e30


def greedy_support(c: np.ndarray, lower: np.ndarray, capacity: np.ndarray, slack: np.ndarray):
    """``max c @ lambda`` over ``{lower <= lambda <= lower + capacity, sum(lambda) = 1}``.

    Rows of ``c`` (m, N) with their bounds (m, N) and leftover mass (m, 1): the greedy fill of
    :func:`dcm_gym.planning.certificate.bounded_simplex_support`, which calls it (exact LP value).
    """
    lead, width = c.shape[:-1], c.shape[-1]
    if not (  # the callers' usual layout needs no broadcasting (a third of a small call)
        c.ndim == 2
        and np.shape(lower) == c.shape
        and np.shape(capacity) == c.shape
        and np.shape(slack) == (c.shape[0], 1)
    ):
        c = np.reshape(c, (-1, width))
        lower = np.broadcast_to(lower, lead + (width,)).reshape(-1, width)
        capacity = np.broadcast_to(capacity, lead + (width,)).reshape(-1, width)
        slack = np.broadcast_to(slack, lead + (1,)).reshape(-1, 1)
    order = np.argsort(-c, axis=-1)
    # np.take_along_axis through flat indices: the same elements, a third faster for small m
    flat = order + (np.arange(c.shape[0]) * width)[:, None]
    ranked = c.ravel()[flat]
    caps = capacity.ravel()[flat]
    before = np.cumsum(caps, axis=-1)
    before -= caps
    fill = np.subtract(slack, before, out=before)
    np.maximum(fill, 0.0, out=fill)
    np.minimum(fill, caps, out=fill)  # np.clip(slack - before, 0, caps)
    value = np.einsum("mk,mk->m", c, lower) + np.einsum("mk,mk->m", ranked, fill)
    return value.reshape(lead)


class PrunedCounts:
    """The pruned batch path of :class:`~dcm_gym.planning.costmodel.CostModel` (a mixin).

    Reads the model's ``n``, ``lower``, ``_capacity``, ``_slack``, ``_n_points``,
    ``_vertices_T``, ``_stance_groups`` with ``_fused`` (a ``FusedStance`` or ``None`` per
    group), ``scenario``, ``feasibility``, ``robot``, ``stance_groups``, ``group_points`` and
    ``check``.
    """

    def _row_table(self) -> dict:
        """Rows of every waypoint with a polytope, stacked in waypoint order (built on demand).

        Rebuilt when the set of stances with a polytope changes (``_fused`` entries set to
        None fall back to piqp per point).
        """
        key = tuple(d is None for d in self._fused)
        if self._pruned is not None and self._pruned["key"] == key:
            return self._pruned
        parts = {"F": [], "T": [], "off": [], "row_wp": [], "pos": [], "low": [], "high": []}
        parts["pair_wp"], parts["pair_contact"] = [], []
        waypoints_with_rows, row_starts, waypoints_fused, pair_starts = [], [], [], []
        data_of = {}
        rows_so_far = pairs_so_far = 0
        for (_s, waypoints), data in zip(self._stance_groups, self._fused, strict=True):
            if data is None:
                continue
            R = data.force_rows.shape[0]
            reach = data.reach
            contacts = reach.positions.shape[0]
            for i in waypoints:
                data_of[int(i)] = data
                waypoints_fused.append(int(i))
                pair_starts.append(pairs_so_far)
                parts["pair_wp"].append(np.full(contacts, i))
                parts["pair_contact"].append(np.arange(contacts))
                parts["pos"].append(reach.positions)
                parts["low"].append(reach.low_sq)
                parts["high"].append(reach.high_sq)
                pairs_so_far += contacts
                if R == 0:
                    continue
                waypoints_with_rows.append(int(i))
                row_starts.append(rows_so_far)
                parts["F"].append(data.force_rows)
                parts["T"].append(data.torque_rows)
                parts["off"].append(data.offsets)
                parts["row_wp"].append(np.full(R, i))
                rows_so_far += R
        cat = {k: (np.concatenate(v) if v else None) for k, v in parts.items()}
        T = cat["T"] if cat["T"] is not None else np.zeros((0, 3))
        row_wp = cat["row_wp"] if cat["row_wp"] is not None else np.zeros(0, dtype=np.int64)
        table = {
            "key": key,
            "F": cat["F"] if cat["F"] is not None else np.zeros((0, 3)),
            "T": T,
            "tz": np.stack([-T[:, 1], T[:, 0], np.zeros(T.shape[0])], axis=1),
            "off": cat["off"] if cat["off"] is not None else np.zeros(0),
            "row_wp": row_wp,
            "row_starts": np.array(row_starts, dtype=np.int64),
            "waypoints_with_rows": np.array(waypoints_with_rows, dtype=np.int64),
            "waypoints": np.array(waypoints_fused, dtype=np.int64),
            "pair_starts": np.array(pair_starts, dtype=np.int64),
            "pair_wp": cat["pair_wp"],
            "pair_contact": cat["pair_contact"],
            "pos": cat["pos"],
            "low_sq": cat["low"],
            "high_sq": cat["high"],
            "data_of": data_of,
            "pair_slices": {
                i: slice(int(a), int(b))
                for i, a, b in zip(
                    waypoints_fused,
                    pair_starts,
                    [*pair_starts[1:], pairs_so_far],
                    strict=True,
                )
            },
        }
        table["static"] = np.concatenate(
            [table["F"], table["T"], table["tz"], table["off"][:, None]], axis=1
        )
        table.update(self._padded_groups(waypoints_with_rows, row_starts))
        self._pruned = table
        return table

    def _padded_groups(self, waypoints_with_rows: list, row_starts: list) -> dict:
        """Each stance's rows ``[F T]`` (R_s, 6) and offsets, padded to one (groups, R, ...) block.

        Padding rows have ``[F T] = 0`` and the offset :data:`_PAD_OFFSET`: their value is
        ``-_PAD_OFFSET`` at every point, so they are never open and never fail.
        """
        groups = [d for d in self._fused if d is not None and d.force_rows.shape[0]]
        width = max((d.force_rows.shape[0] for d in groups), default=0)
        FT = np.zeros((len(groups), width, 6))
        off = np.full((len(groups), width), _PAD_OFFSET)
        for g, data in enumerate(groups):
            R = data.force_rows.shape[0]
            FT[g, :R, :3], FT[g, :R, 3:], off[g, :R] = (
                data.force_rows,
                data.torque_rows,
                data.offsets,
            )
        index = {id(d): g for g, d in enumerate(groups)}
        wp_group = np.full(self.n, -1, dtype=np.int64)
        wp_row_start = np.zeros(self.n, dtype=np.int64)
        wp_rows = np.zeros(self.n, dtype=np.int64)
        data_of = {}
        for (_s, waypoints), data in zip(self._stance_groups, self._fused, strict=True):
            for i in waypoints:
                data_of[int(i)] = data
        for i, start in zip(waypoints_with_rows, row_starts, strict=True):
            wp_group[i] = index[id(data_of[i])]
            wp_row_start[i] = start
            wp_rows[i] = data_of[i].force_rows.shape[0]
        return {
            "group_FT_T": np.ascontiguousarray(np.swapaxes(FT, 1, 2)),
            "group_off": off,
            "wp_group": wp_group,
            "wp_row_start": wp_row_start,
            "wp_rows": wp_rows,
        }

    def _prune(self, Ps: np.ndarray) -> dict:
        """Settle what the supports settle, for k stacked point sets Ps (k, n + 2, 3).

        Returns ``status`` (k, n) int8: 1 every point of Q_i passes, 0 every point fails, -1
        per-point test needed (also for waypoints of stances without a polytope, which the
        caller sends to piqp), with the rows left open: ``open_set`` (m,) their point set j,
        ``open_rows`` (m,) their rows of the stacked row table, ``open_G`` (m, 3) and
        ``open_h`` (m,) their affine forms (in (j, row) order), and the open reach sides
        ``low_open``, ``high_open`` (k, pairs) of the stacked (waypoint, contact) table.

        Rows are screened from the cheapest bound to the exact one, each only where the
        previous left them open: waypoints whose reach already fails need no row; then the
        hull's bounding box; then the relaxation of the bounded simplex (capacities dropped);
        then the exact greedy support. Every bound is sound with the margin :data:`SAFETY`,
        so the rows left open and the per-point decisions do not depend on the order.
        """
        table = self._row_table()
        k, n = Ps.shape[0], self.n
        robot = self.robot
        a = robot.mass / robot.b**2 / robot.weight  # f = a (q - v) + c e_z, normalized
        c = robot.mass * robot.gravity / robot.weight
        status = np.full((k, n), -1, dtype=np.int8)
        fused = table["waypoints"]
        empty = np.zeros(0, dtype=np.int64)
        result = {
            "status": status,
            "table": table,
            "open_set": empty,
            "open_rows": empty,
            "open_G": np.zeros((0, 3)),
            "open_h": np.zeros(0),
        }
        if fused.size == 0:
            return result
        box = self._hull_boxes(Ps)  # (k, n, 6): max x, y, z, then -min x, y, z
        # reach limits of every (waypoint, contact) pair against the hull's bounding box
        pair_wp, pos = table["pair_wp"], table["pos"]
        hi_b, lo_b = box[:, pair_wp, :3], -box[:, pair_wp, 3:]  # (k, pairs, 3)
        far_sq = np.sum(np.maximum((hi_b - pos) ** 2, (lo_b - pos) ** 2), axis=-1)
        near_sq = np.sum(np.maximum(np.maximum(lo_b - pos, pos - hi_b), 0.0) ** 2, axis=-1)
        high_open = far_sq > table["high_sq"] - SAFETY
        low_open = near_sq < table["low_sq"] + SAFETY
        reach_fails = (near_sq > table["high_sq"] + SAFETY) | (far_sq < table["low_sq"] - SAFETY)
        starts = table["pair_starts"]
        wp_fail = np.logical_or.reduceat(reach_fails, starts, axis=1)  # (k, fused)
        wp_open = np.logical_or.reduceat(high_open | low_open, starts, axis=1)
        result["low_open"], result["high_open"] = low_open, high_open
        failing = np.zeros((k, n), dtype=bool)
        failing[:, fused] = wp_fail
        opened = np.zeros((k, n), dtype=bool)
        opened[:, fused] = wp_open
        if table["row_wp"].size:
            self._prune_rows(Ps, table, failing, opened, result, a, c)
        status[:, fused] = np.where(failing[:, fused], 0, np.where(opened[:, fused], -1, 1))
        return result

    def _prune_rows(self, Ps, table, failing, opened, result, a: float, c: float) -> None:
        """The row stage of :meth:`_prune`: mark failing and open hulls, list the open rows.

        For every hull still alive (its reach does not already fail) and every row of its
        stance, the row's values at the N points of P (the bounded simplex's corners), at the
        lower bounds' point ``lower_i @ P`` and at the origin (the constant h) come from one
        product ``X @ [F T]^T - off``: with ``u = q - v_i``, a row's value at CoM q is
        ``F.(a u + c e_z) + T.(a v_i x q + c (q_y, -q_x, 0)) - off``, linear in the 6-vector
        X(q). The relaxation (capacities dropped) bounds each row over Q_i from them; the
        exact greedy support settles what it leaves open. The open rows' affine forms for the
        per-point test are then formed by :meth:`_row_forms` (the same arithmetic as the
        per-point reference, whatever screened them).
        """
        limit = self._limit
        N = Ps.shape[1]
        groups = table["wp_group"]
        jj, ii = np.nonzero(~failing & (groups >= 0)[None, :])  # alive hulls with rows
        if jj.size == 0:
            return
        v = Ps[jj, ii][:, None, :]  # (m, 1, 3)
        low_point = np.einsum("mj,mjd->md", self.lower[ii], Ps[jj])  # lower_i @ P, (m, 3)
        q = np.concatenate([Ps[jj], low_point[:, None], np.zeros((jj.size, 1, 3))], axis=1)
        X = np.empty(q.shape[:2] + (6,))  # (m, N + 2, 6)
        np.subtract(q, v, out=X[..., :3])
        X[..., :3] *= a
        X[..., 2] += c
        X[..., 3] = a * (v[..., 1] * q[..., 2] - v[..., 2] * q[..., 1]) + c * q[..., 1]
        X[..., 4] = a * (v[..., 2] * q[..., 0] - v[..., 0] * q[..., 2]) - c * q[..., 0]
        X[..., 5] = a * (v[..., 0] * q[..., 1] - v[..., 1] * q[..., 0])
        g = groups[ii]
        values = np.matmul(X, table["group_FT_T"][g])  # (m, N + 2, R)
        values -= table["group_off"][g][:, None, :]
        h = values[:, N + 1]  # (m, R)
        base = values[:, N]  # the row at lower_i @ P: c.lower + h
        corners = values[:, :N]
        slack = self._slack[ii][:, None]
        fails = base + slack * (corners.min(axis=1) - h) > limit + SAFETY
        failing[jj, ii] |= fails.any(axis=1)
        pp, tt = np.nonzero(base + slack * (corners.max(axis=1) - h) > limit - SAFETY)
        if pp.size:
            C = corners[pp, :, tt] - h[pp, tt][:, None]  # (o, N): the row's c = P @ G^T
            rows_i = ii[pp]
            exact = greedy_support(
                C, self.lower[rows_i], self._capacity[rows_i], self._slack[rows_i][:, None]
            )
            keep = exact + h[pp, tt] > limit - SAFETY
            pp, tt = pp[keep], tt[keep]
        if pp.size == 0:
            return
        j_open, i_open = jj[pp], ii[pp]
        opened[j_open, i_open] = True
        rr = table["wp_row_start"][i_open] + tt
        order = np.lexsort((rr, j_open))  # by point set, then row
        j_open, rr = j_open[order], rr[order]
        G, h_open = self._row_forms(Ps, j_open, rr, a, c)
        result.update(open_set=j_open, open_rows=rr, open_G=G, open_h=h_open)

    def _row_forms(self, Ps: np.ndarray, jj: np.ndarray, rr: np.ndarray, a: float, c: float):
        """The affine forms ``G q + h`` of rows ``rr`` of the stacked table for point sets ``jj``.

        A row's value at CoM q for the fixed v of its waypoint is
        ``F.(a (q - v) + c e_z) + T.(a v x q + c q x e_z) - off``
        ``= q . (a F + a T x v + c (-T_y, T_x, 0)) + c F_z - a F.v - off``.
        Elementwise, so a row's G and h do not depend on which other rows are formed.
        """
        table = self._row_table()
        static = table["static"][rr]  # (m, 10): F, T, (-T_y, T_x, 0), off
        F, T, tz, off = static[:, 0:3], static[:, 3:6], static[:, 6:9], static[:, 9]
        v = Ps[jj, table["row_wp"][rr]]  # (m, 3)
        cross = np.stack(
            [
                T[:, 1] * v[:, 2] - T[:, 2] * v[:, 1],
                T[:, 2] * v[:, 0] - T[:, 0] * v[:, 2],
                T[:, 0] * v[:, 1] - T[:, 1] * v[:, 0],
            ],
            axis=-1,
        )
        G = a * F + a * cross + c * tz
        h = c * F[:, 2] - a * (F[:, 0] * v[:, 0] + F[:, 1] * v[:, 1] + F[:, 2] * v[:, 2])
        h -= off
        return G, h

    def _hull_boxes(self, Ps: np.ndarray) -> np.ndarray:
        """Bounding boxes of every hull: supports of +-x, +-y, +-z over each Lambda_i, (k, n, 6).

        The greedy fill of :func:`greedy_support`, with one sort per direction shared by all
        waypoints (the direction's values are the coordinates of P, the same for every i).
        """
        coords = np.swapaxes(Ps, 1, 2)  # (k, 3, N)
        c_box = np.concatenate([coords, -coords], axis=1)  # (k, 6, N)
        order = np.argsort(-c_box, axis=-1)
        width = c_box.shape[-1]
        ranked = c_box.ravel()[
            order + np.arange(0, c_box.size, width).reshape(order.shape[:-1] + (1,))
        ]
        caps = self._capacity[:, order]  # (n, k, 6, N)
        before = np.cumsum(caps, axis=-1)
        before -= caps
        fill = np.subtract(self._slack[:, None, None, None], before, out=before)
        np.maximum(fill, 0.0, out=fill)
        np.minimum(fill, caps, out=fill)
        box = np.einsum("kdj,nj->nkd", c_box, self.lower) + np.einsum("kdj,nkdj->nkd", ranked, fill)
        return np.swapaxes(box, 0, 1)  # (k, n, 6)

    def _feasible_counts_pruned(self, Ps: np.ndarray) -> np.ndarray:
        """#F_i for k stacked point sets Ps (k, n + 2, 3): pruning, then open rows per point.

        Returns:
            Feasible counts (k, n), floats.
        """
        k, n = Ps.shape[0], self.n
        if k == 0:
            return np.zeros((k, n))
        limit = self._limit
        pruned = self._prune(Ps)
        status, table = pruned["status"], pruned["table"]
        feasible = np.where(status == 1, self._n_points, 0).astype(np.float64)
        if table["key"] and any(table["key"]):  # stances without a polytope
            for group, data in zip(self.stance_groups, self._fused, strict=True):
                if data is not None:
                    continue
                stance = self.scenario.stances[group.stance]  # no polytope: piqp per point
                for j in range(k):
                    q, q_minus_v, owner = self.group_points(group, Ps[j])
                    ok = self.check(q, q_minus_v, stance, "qp")
                    feasible[j] += np.bincount(owner, weights=ok, minlength=n)
        todo = np.nonzero(status == -1)
        if todo[0].size == 0:
            return feasible
        data_of, pair_slices = table["data_of"], table["pair_slices"]
        # the open rows of each (j, i), in row order: runs of (j, waypoint) in the open list
        owner = pruned["open_set"] * n + table["row_wp"][pruned["open_rows"]]
        runs = {}
        if owner.size:
            cuts = (np.flatnonzero(owner[1:] != owner[:-1]) + 1).tolist()
            bounds = [0, *cuts, owner.size]
            runs = {int(owner[s]): (s, e) for s, e in zip(bounds[:-1], bounds[1:], strict=True)}
        low_open, high_open = pruned["low_open"], pruned["high_open"]
        reach_only: dict[tuple[int, int], list[int]] = {}  # (j, id(stance data)) -> waypoints
        for j, i in zip(todo[0].tolist(), todo[1].tolist(), strict=True):
            data = data_of.get(i)
            if data is None:
                continue  # a stance without a polytope: counted above
            run = runs.get(j * n + i)
            if run is None:  # only reach sides open: counted with its stance's other hulls
                reach_only.setdefault((j, id(data)), []).append(i)
                continue
            pairs = pair_slices[i]
            low, high = low_open[j, pairs], high_open[j, pairs]
            sides = [
                (contact, bool(low[contact]), bool(high[contact]))
                for contact in np.flatnonzero(low | high).tolist()
            ]
            G, h = pruned["open_G"][run[0] : run[1]], pruned["open_h"][run[0] : run[1]]
            feasible[j, i] = self._count_points(Ps[j], i, data, G, h, sides, limit)
        for (j, _), waypoints in reach_only.items():
            low = np.logical_or.reduce([low_open[j, pair_slices[i]] for i in waypoints])
            high = np.logical_or.reduce([high_open[j, pair_slices[i]] for i in waypoints])
            sides = [
                (contact, bool(low[contact]), bool(high[contact]))
                for contact in np.flatnonzero(low | high).tolist()
            ]
            data = data_of[waypoints[0]]
            feasible[j, waypoints] = self._count_reach(Ps[j], waypoints, data, sides)
        return feasible

    def _count_reach(self, P, waypoints: list[int], data, sides) -> np.ndarray:
        """#F_i of hulls of one stance whose rows all hold: the per-point reach test.

        The hulls share the stance's contacts, so their points are tested together against
        the union of their open sides: a side settled for one hull by its bounding box (with
        the margin :data:`SAFETY`) holds at every point of that hull, so testing it there too
        changes no decision.

        Returns:
            The feasible counts of ``waypoints``, in order (int64).
        """
        PT = np.ascontiguousarray(P.T)
        blocks = [PT @ self._vertices_T[i] for i in waypoints]
        q = blocks[0] if len(blocks) == 1 else np.concatenate(blocks, axis=1)  # (3, m)
        reach = data.reach
        ok = None
        for contact, check_low, check_high in sides:
            d = q - reach.positions_T[:, contact : contact + 1]
            d *= d  # dist_sq = d0 d0 + d1 d1 + d2 d2, in that order
            dist_sq = d[0] + d[1]
            dist_sq += d[2]
            if check_low:
                good = dist_sq >= reach.low_sq[contact]
                if check_high:
                    good &= dist_sq <= reach.high_sq[contact]
            else:
                good = dist_sq <= reach.high_sq[contact]
            if ok is None:
                ok = good
            else:
                ok &= good
        if len(blocks) == 1:
            return np.array([np.count_nonzero(ok)], dtype=np.int64)
        starts = np.cumsum([0] + [b.shape[1] for b in blocks[:-1]])
        return np.add.reduceat(ok, starts, dtype=np.int64)

    def _count_points(self, P, i, data, G, h, sides, limit) -> int:
        """#F_i by the per-point test of the open rows and reach limits (in point blocks)."""
        OT = self._vertices_T[i]
        M = OT.shape[1]
        PT = np.ascontiguousarray(P.T)
        reach = data.reach
        low_sq, high_sq = reach.low_sq, reach.high_sq
        columns = [reach.positions_T[:, c : c + 1] for c in range(reach.positions_T.shape[1])]
        threshold = (limit - h)[:, None]
        step = max(1024, min(_CHUNK_POINTS, _CHUNK_ENTRIES // max(G.shape[0], 1)))
        count = 0
        for start in range(0, M, step):
            q = PT @ OT[:, start : start + step]  # (3, m)
            ok = None
            for contact, check_low, check_high in sides:
                d = q - columns[contact]
                d *= d  # dist_sq = d0 d0 + d1 d1 + d2 d2, in that order
                dist_sq = d[0] + d[1]
                dist_sq += d[2]
                if check_low:
                    good = dist_sq >= low_sq[contact]
                    if check_high:
                        good &= dist_sq <= high_sq[contact]
                else:
                    good = dist_sq <= high_sq[contact]
                if ok is None:
                    ok = good
                else:
                    ok &= good
            if G.shape[0]:
                if ok is not None:
                    idx = np.flatnonzero(ok)
                    if idx.size < 0.9 * ok.size:
                        q = q[:, idx]
                    else:
                        idx = None
                bad = np.any(G @ q > threshold, axis=0)
                if ok is None:
                    count += q.shape[1] - int(np.count_nonzero(bad))
                elif idx is None:
                    count += int(np.count_nonzero(ok & ~bad))
                else:
                    count += idx.size - int(np.count_nonzero(bad))
            else:
                count += int(np.count_nonzero(ok))
        return count
