"""Shared random instances and the brute-force enumeration for the bounded-hull tests."""

import itertools


def random_bounds(rng, n, degenerate=0.0):
    """Random nonempty bounds (redrawn until the box meets the plane)."""
    while True:
        lo = rng.uniform(0.0, 1.0 / n, n) * rng.uniform(0.2, 1.0)
        hi = lo + rng.uniform(0.0, 2.5 / n, n)
        mask = rng.random(n) < degenerate
        hi[mask] = lo[mask]
        if lo.sum() <= 1.0 <= hi.sum():
            return lo, hi


def brute_force_vertices(lo, hi):
    """Every candidate of the paper's enumeration, kept when feasible, deduplicated."""
    n = len(lo)
    found = set()
    for j in range(n):
        others = [i for i in range(n) if i != j]
        for choice in itertools.product([0, 1], repeat=n - 1):
            a = [0.0] * n
            for i, c in zip(others, choice, strict=True):
                a[i] = hi[i] if c else lo[i]
            a[j] = 1.0 - sum(a[i] for i in others)
            if lo[j] - 1e-12 <= a[j] <= hi[j] + 1e-12:
                a[j] = min(max(a[j], lo[j]), hi[j])
                found.add(tuple(round(x, 10) for x in a))
    return found
