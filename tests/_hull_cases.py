"""Shared random instances for the bounded-hull tests."""


def random_bounds(rng, n, degenerate=0.0):
    """Random nonempty bounds (redrawn until the box meets the plane)."""
    while True:
        lo = rng.uniform(0.0, 1.0 / n, n) * rng.uniform(0.2, 1.0)
        hi = lo + rng.uniform(0.0, 2.5 / n, n)
        mask = rng.random(n) < degenerate
        hi[mask] = lo[mask]
        if lo.sum() <= 1.0 <= hi.sum():
            return lo, hi
