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


def greedy_support(c: np.ndarray, lower: np.ndarray, capacity: np.ndarray, slack: np.ndarray):
    """``max c @ lambda`` over ``{lower <= lambda <= lower + capacity, sum(lambda) = 1}``.

    Rows of ``c`` (m, N) with their bounds (m, N) and leftover mass (m, 1): the greedy fill of
    :func:`dcm_gym.planning.certificate.bounded_simplex_support`, which calls it (exact LP value).
    """
    order = np.argsort(-c, axis=-1)
    ranked = np.take_along_axis(c, order, axis=-1)
    caps = np.take_along_axis(capacity, order, axis=-1)
    before = np.cumsum(caps, axis=-1) - caps
    fill = np.clip(slack - before, 0.0, caps)
    return np.einsum("mk,mk->m", c, lower) + np.einsum("mk,mk->m", ranked, fill)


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
            "row_lower": self.lower[row_wp],
            "row_capacity": self._capacity[row_wp],
            "row_slack": self._slack[row_wp],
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
        }
        self._pruned = table
        return table

    def _prune(self, Ps: np.ndarray) -> dict:
        """Settle what the supports settle, for k stacked point sets Ps (k, n + 2, 3).

        Returns ``status`` (k, n) int8: 1 every point of Q_i passes, 0 every point fails, -1
        per-point test needed (also for waypoints of stances without a polytope, which the
        caller sends to piqp), with the row values ``G`` (k, rows, 3), ``h`` (k, rows), the
        open rows ``row_open`` (k, rows) and the open reach sides ``low_open``, ``high_open``
        (k, pairs) of the stacked row and (waypoint, contact) tables.
        """
        table = self._row_table()
        k, N = Ps.shape[0], Ps.shape[1]
        n = self.n
        limit = self._limit
        robot = self.robot
        a = robot.mass / robot.b**2 / robot.weight  # f = a (q - v) + c e_z, normalized
        c = robot.mass * robot.gravity / robot.weight
        status = np.full((k, n), -1, dtype=np.int8)
        fused = table["waypoints"]
        if fused.size == 0:
            return {"status": status, "table": table}
        # bounding boxes of all hulls: supports of +-x, +-y, +-z over each Lambda_i
        coords = np.swapaxes(Ps, 1, 2)  # (k, 3, N)
        c_box = np.concatenate([coords, -coords], axis=1)  # (k, 6, N)
        c_box = np.broadcast_to(c_box[:, None], (k, n, 6, N)).reshape(-1, N)
        shape = (k, n, 6, N)
        box = greedy_support(
            c_box,
            np.broadcast_to(self.lower[None, :, None], shape).reshape(c_box.shape),
            np.broadcast_to(self._capacity[None, :, None], shape).reshape(c_box.shape),
            np.broadcast_to(self._slack[None, :, None, None], (k, n, 6, 1)).reshape(-1, 1),
        ).reshape(k, n, 6)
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
        # rows: value at CoM q for fixed v = F.(a (q - v) + c e_z) + T.(a v x q + c q x e_z) - off
        #   = q . (a F + a T x v + c (-T_y, T_x, 0)) + c F_z - a F.v - off
        F, T = table["F"], table["T"]
        G = h = row_open = None
        with_rows = table["waypoints_with_rows"]
        if with_rows.size:
            v = Ps[:, table["row_wp"]]  # (k, rows, 3)
            cross = np.stack(
                [
                    T[:, 1] * v[..., 2] - T[:, 2] * v[..., 1],
                    T[:, 2] * v[..., 0] - T[:, 0] * v[..., 2],
                    T[:, 0] * v[..., 1] - T[:, 1] * v[..., 0],
                ],
                axis=-1,
            )
            G = a * F + a * cross + c * table["tz"]  # (k, rows, 3)
            h = c * F[:, 2] - a * (F[:, 0] * v[..., 0] + F[:, 1] * v[..., 1] + F[:, 2] * v[..., 2])
            h -= table["off"]
            # over Lambda_i the row is lambda @ (P @ G^T) + h. Relaxation first (lambda >=
            # lower, sum = 1, capacities dropped): largest <= c.lower + slack max(c), smallest
            # >= c.lower + slack min(c); the exact greedy support only where it stays open
            C = np.einsum("krd,knd->krn", G, Ps)
            base = np.einsum("krn,rn->kr", C, table["row_lower"]) + h
            slack = table["row_slack"]
            row_open = base + slack * C.max(axis=2) > limit - SAFETY
            row_fails = base + slack * C.min(axis=2) > limit + SAFETY
            jj, rr = np.nonzero(row_open)
            if jj.size:
                exact = greedy_support(
                    C[jj, rr],
                    table["row_lower"][rr],
                    table["row_capacity"][rr],
                    slack[rr][:, None],
                )
                row_open[jj, rr] = exact + h[jj, rr] > limit - SAFETY
            column = np.searchsorted(fused, with_rows)
            rows_fail = np.logical_or.reduceat(row_fails, table["row_starts"], axis=1)
            rows_open = np.logical_or.reduceat(row_open, table["row_starts"], axis=1)
            wp_fail[:, column] |= rows_fail
            wp_open[:, column] |= rows_open
        status[:, fused] = np.where(wp_fail, 0, np.where(wp_open, -1, 1))
        return {
            "status": status,
            "table": table,
            "G": G,
            "h": h,
            "row_open": row_open,
            "low_open": low_open,
            "high_open": high_open,
        }

    def _feasible_counts_pruned(self, Ps: np.ndarray) -> np.ndarray:
        """#F_i for k stacked point sets Ps (k, n + 2, 3): pruning, then open rows per point.

        Returns:
            Feasible counts (k, n), floats.
        """
        k, n = Ps.shape[0], self.n
        feasible = np.zeros((k, n))
        if k == 0:
            return feasible
        limit = self._limit
        pruned = self._prune(Ps)
        status, table = pruned["status"], pruned["table"]
        feasible[status == 1] = np.broadcast_to(self._n_points, (k, n))[status == 1]
        if any(data is None for data in self._fused):
            for group, data in zip(self.stance_groups, self._fused, strict=True):
                if data is not None:
                    continue
                stance = self.scenario.stances[group.stance]  # no polytope: piqp per point
                for j in range(k):
                    q, q_minus_v, owner = self.group_points(group, Ps[j])
                    ok = self.check(q, q_minus_v, stance, "qp")
                    feasible[j] += np.bincount(owner, weights=ok, minlength=n)
        fused = table["waypoints"]
        with_rows = table["waypoints_with_rows"]
        row_starts = table["row_starts"]
        row_ends = np.append(row_starts[1:], table["row_wp"].size)
        pair_starts = table["pair_starts"]
        pair_ends = np.append(pair_starts[1:], table["pair_wp"].size)
        for j, i in zip(*np.nonzero(status == -1), strict=True):
            col = int(np.searchsorted(fused, i))
            if col >= fused.size or fused[col] != i:
                continue  # a stance without a polytope: counted above
            data = table["data_of"][int(i)]
            pairs = slice(pair_starts[col], pair_ends[col])
            low, high = pruned["low_open"][j, pairs], pruned["high_open"][j, pairs]
            sides = [
                (int(contact), bool(low[contact]), bool(high[contact]))
                for contact in np.flatnonzero(low | high)
            ]
            r = int(np.searchsorted(with_rows, i))
            if r < with_rows.size and with_rows[r] == i:
                block = slice(row_starts[r], row_ends[r])
                rows = np.flatnonzero(pruned["row_open"][j, block]) + row_starts[r]
                G, h = pruned["G"][j, rows], pruned["h"][j, rows]
            else:
                G, h = np.zeros((0, 3)), np.zeros(0)
            feasible[j, i] = self._count_points(Ps[j], i, data, G, h, sides, limit)
        return feasible

    def _count_points(self, P, i, data, G, h, sides, limit) -> int:
        """#F_i by the per-point test of the open rows and reach limits (in point blocks)."""
        OT = self._vertices_T[i]
        M = OT.shape[1]
        PT = np.ascontiguousarray(P.T)
        reach = data.reach
        pos, low_sq, high_sq = reach.positions, reach.low_sq, reach.high_sq
        threshold = (limit - h)[:, None]
        step = max(1024, min(_CHUNK_POINTS, _CHUNK_ENTRIES // max(G.shape[0], 1)))
        count = 0
        for start in range(0, M, step):
            q = PT @ OT[:, start : start + step]  # (3, m)
            ok = None
            for contact, check_low, check_high in sides:
                d = q - pos[contact][:, None]
                dist_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
                good = dist_sq >= low_sq[contact] if check_low else None
                if check_high:
                    high = dist_sq <= high_sq[contact]
                    good = high if good is None else good & high
                ok = good if ok is None else ok & good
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
