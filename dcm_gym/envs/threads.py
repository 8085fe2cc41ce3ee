"""One BLAS thread per vector-env worker process.

g(V) of (38) is a chain of small matrix products. In a worker of SB3's ``SubprocVecEnv`` or
Gymnasium's ``AsyncVectorEnv`` each process would otherwise start its own pool of OpenBLAS
threads (one per core), so ``k`` workers on ``c`` cores run ``k * c`` threads that stall one
another (issue 11 measured one BLAS thread 6.4x faster for g on ``flat_walk``). Every
:class:`dcm_gym.envs.VrpPlacementEnv` built in a child process of :mod:`multiprocessing`
therefore calls :func:`limit_worker_threads`; environments in the main process leave the
user's thread settings alone.
"""

from __future__ import annotations

import multiprocessing
import os

from dcm_gym.errors import InvalidArgumentError

__all__ = ["WORKER_THREADS_VARIABLE", "in_worker_process", "limit_worker_threads"]

#: Environment variable overriding the per-worker thread count ("0" leaves workers alone).
WORKER_THREADS_VARIABLE = "DCM_GYM_WORKER_THREADS"

_limiter = None  # the active threadpoolctl limiter of this process


def in_worker_process() -> bool:
    """True in a child process started by :mod:`multiprocessing` (vector-env workers)."""
    return multiprocessing.parent_process() is not None


def limit_worker_threads(limit: int | None = None, *, force: bool = False) -> bool:
    """Limit the BLAS and OpenMP thread pools of this process, if it is a worker.

    Args:
        limit: threads per pool; default the ``DCM_GYM_WORKER_THREADS`` environment variable,
            else 1. 0 disables the limit.
        force: limit even in a main process.

    Returns:
        True when a limit is in force in this process.
    """
    global _limiter
    if not force and not in_worker_process():
        return False
    if limit is None:
        text = os.environ.get(WORKER_THREADS_VARIABLE, "").strip() or "1"
        try:
            limit = int(text)
        except ValueError:
            raise InvalidArgumentError(
                f"{WORKER_THREADS_VARIABLE}: expected an integer >= 0 (threads per worker, 0 for "
                f"no limit), got {text!r}"
            ) from None
    if limit <= 0:
        return False
    from threadpoolctl import threadpool_limits

    import dcm_gym.planning  # noqa: F401 - load numpy's and scipy's BLAS before limiting them

    # Kept for the life of the process (threadpoolctl restores the old limits only on exit
    # of a ``with`` block); re-applied on every call so libraries loaded later are limited.
    _limiter = threadpool_limits(limits=int(limit))
    return True
