"""Fan independent jobs out over local processes or a Ray cluster, results in input order.

:func:`map_ordered` runs ``function(item)`` for every item and yields the results in the
items' order, whatever order they finish in, so a parallel run gives the same rows as a
serial one (every job the package fans out is seeded by its item, never by a shared random
stream). Backends:

- serial (``workers=1`` and no ``ray_address``): a plain loop in this process;
- local processes (``workers=K``): a spawn-context process pool of K workers;
- Ray (``ray_address="auto"`` or ``"ray://host:10001"``, or ``ray_address="local"`` for a
  local Ray of ``workers`` CPUs): one Ray task per item; needs the ``ray`` extra
  (``pip install "dcm_gym[ray]"``).

Every worker limits BLAS and OpenMP to one thread (the thread variables it starts with, and
threadpoolctl for what is loaded): K workers on K cores would otherwise oversubscribe them,
and OpenBLAS's threads stall under such load.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from dcm_gym._validation import short
from dcm_gym.errors import InvalidArgumentError

__all__ = ["map_ordered", "check_parallel_arguments", "limit_threads"]


def limit_threads() -> None:
    """Limit BLAS/OpenMP pools of this process to one thread (a worker's initializer)."""
    try:
        from threadpoolctl import threadpool_limits
    except ModuleNotFoundError:  # pragma: no cover - threadpoolctl ships with scipy's stack
        return
    threadpool_limits(limits=1)


_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def _one_thread_environment():
    """Set the BLAS/OpenMP thread variables to 1 (unless set) while worker processes start.

    Spawned workers inherit the environment, and a BLAS library reads it when it loads, so
    libraries a worker loads later (scipy's own OpenBLAS, torch's OpenMP) start with one
    thread too; threadpoolctl can limit only the libraries already loaded.
    """
    saved = {name: os.environ.get(name) for name in _THREAD_VARIABLES}
    for name, value in saved.items():
        if value is None:
            os.environ[name] = "1"
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)


def _call_limited(function: Callable, item: Any) -> Any:
    limit_threads()
    return function(item)


def check_parallel_arguments(workers: int, ray_address: str | None) -> tuple[int, str | None]:
    """Validate ``workers`` (>= 1) and ``ray_address`` (None or a non-empty string).

    Raises:
        InvalidArgumentError: naming the argument.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidArgumentError(f"workers: must be an integer >= 1, got {short(workers)}")
    if ray_address is not None and (not isinstance(ray_address, str) or not ray_address):
        raise InvalidArgumentError(
            "ray_address: expected 'auto', 'local', or a Ray address string, got "
            f"{short(ray_address)}"
        )
    return int(workers), ray_address


def _ray(workers: int, address: str):
    try:
        import ray
    except ModuleNotFoundError as error:
        raise InvalidArgumentError(
            "ray_address: distributed runs need Ray; install the `ray` extra "
            '(pip install "dcm_gym[ray]")'
        ) from error
    if not ray.is_initialized():
        if address == "local":
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    return ray


def map_ordered(
    function: Callable[[Any], Any],
    items: Sequence[Any] | Iterable[Any],
    *,
    workers: int = 1,
    ray_address: str | None = None,
    on_result: Callable[[int, Any], None] | None = None,
) -> Iterator[Any]:
    """Yield ``function(item)`` for each item, in the items' order.

    Args:
        function: a picklable (module-level) function of one item.
        items: the items (picklable).
        workers: local worker processes (>= 1); with ``ray_address="local"`` the CPUs of the
            local Ray.
        ray_address: None (local processes), ``"local"`` (start a local Ray), ``"auto"``
            (join the running cluster) or a Ray client address.
        on_result: called as ``on_result(index, result)`` as each job finishes (in finishing
            order; use it to advance a progress bar).

    Raises:
        InvalidArgumentError: bad ``workers`` or ``ray_address``, or Ray missing.
    """
    workers, ray_address = check_parallel_arguments(workers, ray_address)
    items = list(items)
    if ray_address is not None:
        yield from _map_ray(function, items, workers, ray_address, on_result)
        return
    if workers == 1 or len(items) < 2:
        for index, item in enumerate(items):
            result = function(item)
            if on_result is not None:
                on_result(index, result)
            yield result
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = mp.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=min(workers, len(items)), mp_context=context, initializer=limit_threads
    ) as pool:
        with _one_thread_environment():  # the workers start during the first submits
            futures = {
                pool.submit(_call_limited, function, item): k for k, item in enumerate(items)
            }
        done: dict[int, Any] = {}
        following = 0
        for future in as_completed(futures):
            index = futures[future]
            done[index] = future.result()
            if on_result is not None:
                on_result(index, done[index])
            while following in done:
                yield done.pop(following)
                following += 1


def _map_ray(function, items, workers, address, on_result):
    ray = _ray(workers, address)
    remote = ray.remote(num_cpus=1)(_call_limited)
    function_ref = ray.put(function)
    pending = {remote.remote(function_ref, item): k for k, item in enumerate(items)}
    done: dict[int, Any] = {}
    following = 0
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            index = pending.pop(ref)
            done[index] = ray.get(ref)
            if on_result is not None:
                on_result(index, done[index])
        while following in done:
            yield done.pop(following)
            following += 1
