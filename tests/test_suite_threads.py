"""The suite's processes run one BLAS thread (tests/conftest.py), as the benchmarks do.

pytest -n 2 puts two processes on the 2 cores; a second OpenBLAS thread per process then
stalls, and the planner's time-budget tests saw a search overrun its deadline by 0.5 s.
"""


def test_numpy_uses_one_blas_thread():
    from threadpoolctl import threadpool_info

    blas = [pool for pool in threadpool_info() if pool.get("user_api") == "blas"]
    assert blas and all(pool["num_threads"] == 1 for pool in blas), blas
