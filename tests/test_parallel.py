"""map_ordered and the parallel evaluation: same rows as a serial run, in the same order."""

import time

import numpy as np
import pytest

from dcm_gym import scenarios
from dcm_gym.errors import DcmGymError
from dcm_gym.parallel import map_ordered


def _slow_square(x):
    # later items finish first, so a pool that yields in finishing order would reorder them
    time.sleep(0.05 * (4 - x) if x < 4 else 0.0)
    return x * x


def _blas_threads(_):
    from threadpoolctl import threadpool_info

    return [pool["num_threads"] for pool in threadpool_info()]


def test_map_ordered_keeps_input_order_with_processes():
    seen = []
    results = list(
        map_ordered(_slow_square, range(6), workers=2, on_result=lambda k, r: seen.append(k))
    )
    assert results == [x * x for x in range(6)]
    assert sorted(seen) == list(range(6))


def test_workers_limit_blas_to_one_thread(monkeypatch):
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.delenv(name, raising=False)  # the workers inherit no limit from here
    counts = list(map_ordered(_blas_threads, range(2), workers=2))
    assert all(c and max(c) == 1 for c in counts), counts


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"workers": 0}, "workers"),
        ({"workers": True}, "workers"),
        ({"workers": 1.5}, "workers"),
        ({"ray_address": ""}, "ray_address"),
        ({"ray_address": 3}, "ray_address"),
    ],
)
def test_bad_parallel_arguments_name_the_argument(kwargs, name):
    with pytest.raises(DcmGymError, match=name):
        list(map_ordered(_slow_square, [1, 2], **kwargs))


def _rows_without_timing(rows):
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


def _evaluate(tmp_path, label, **kwargs):
    from dcm_gym.training.evaluate import run_comparison

    return run_comparison(
        tmp_path / label,
        n_scenarios=3,
        nm_iterations=15,
        methods=("rest", "nelder_mead", "cmaes"),
        scenario_paths=[scenarios.data_dir() / "flat_walk.yaml"],
        progress=False,
        figures=False,
        **kwargs,
    )


def test_parallel_evaluation_rows_equal_the_serial_rows(tmp_path):
    serial = _evaluate(tmp_path, "serial")
    pooled = _evaluate(tmp_path, "pooled", workers=2)
    assert _rows_without_timing(pooled["rows"]) == _rows_without_timing(serial["rows"])
    groups = [r["group"] for r in serial["rows"]]
    assert groups[:3] == ["toro"] * 3 and groups[-3:] == ["user"] * 3
    # the serial rows themselves are the methods' own results: NM from V_ini never ends above
    # the rest VRPs' g, and every g lies in [0, n]
    for r in serial["rows"]:
        assert 0.0 <= r["g"] <= r["n_waypoints"]
    by = {(r["scenario"], r["method"]): r["g"] for r in serial["rows"]}
    for name in {r["scenario"] for r in serial["rows"]}:
        assert by[(name, "nelder_mead")] <= by[(name, "rest")]
    assert "User scenarios" in serial["table"]


@pytest.mark.slow
def test_local_ray_rows_equal_the_serial_rows(tmp_path):
    pytest.importorskip("ray")
    import ray

    serial = _evaluate(tmp_path, "serial")
    try:
        distributed = _evaluate(tmp_path, "ray", workers=2, ray_address="local")
    finally:
        ray.shutdown()
    assert _rows_without_timing(distributed["rows"]) == _rows_without_timing(serial["rows"])


def _rows_without_clocks(rows):
    """Rows without the wall-clock columns (``seconds`` and any ``*_seconds``)."""
    return [
        {k: v for k, v in r.items() if k != "seconds" and not k.endswith("seconds")} for r in rows
    ]


def _evaluate_policy_rollouts(tmp_path, label, rollout_limit=None, **kwargs):
    """The shipped policy on 2 development walks (random-1000003, -1000004), rolled out."""
    pytest.importorskip("pybullet")
    pytest.importorskip("stable_baselines3")
    from dcm_gym.training.evaluate import run_comparison

    return run_comparison(
        tmp_path / label,
        n_scenarios=2,
        held_out_seed=3,
        methods=("policy",),
        include_toro=False,
        rollouts=True,
        rollout_limit=rollout_limit,
        progress=False,
        figures=False,
        **kwargs,
    )


def _check_policy_rows(rows, rolled: int):
    assert [r["scenario"] for r in rows] == ["random-1000003", "random-1000004"]
    assert all(r["method"] == "policy" and r.get("policy_certified") for r in rows)
    assert sum("rollout_success" in r for r in rows) == rolled
    for r in rows[:rolled]:  # the rollout ran: a measured CoM error, not a default
        assert r["durations_feasible"] and 0.0 < r["rollout_com_error_max"] < 0.05


def test_worker_processes_place_with_the_policy_and_roll_out_as_the_serial_run(tmp_path):
    # the policy's placement (torch in each worker) and a PyBullet rollout, bit for bit
    serial = _evaluate_policy_rollouts(tmp_path, "serial", rollout_limit=1)
    pooled = _evaluate_policy_rollouts(tmp_path, "pooled", rollout_limit=1, workers=2)
    _check_policy_rows(serial["rows"], rolled=1)
    assert _rows_without_clocks(pooled["rows"]) == _rows_without_clocks(serial["rows"])


@pytest.mark.slow
def test_local_ray_places_with_the_policy_and_rolls_out_as_the_serial_run(tmp_path):
    pytest.importorskip("ray")
    import ray

    serial = _evaluate_policy_rollouts(tmp_path, "serial")
    try:
        distributed = _evaluate_policy_rollouts(tmp_path, "ray", workers=2, ray_address="local")
    finally:
        ray.shutdown()
    _check_policy_rows(serial["rows"], rolled=2)
    assert _rows_without_clocks(distributed["rows"]) == _rows_without_clocks(serial["rows"])


def test_ray_missing_gives_a_clear_error(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray" or name.startswith("ray."):
            raise ModuleNotFoundError("No module named 'ray'", name="ray")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    with pytest.raises(DcmGymError, match=r"dcm_gym\[ray\]"):
        list(map_ordered(_slow_square, [1, 2], ray_address="local"))


def test_unknown_suite_and_missing_scenario_file_raise(tmp_path):
    from dcm_gym.training.evaluate import run_comparison

    with pytest.raises(DcmGymError, match="suite"):
        run_comparison(tmp_path / "a", n_scenarios=0, suites=["impossible"], progress=False)
    with pytest.raises(DcmGymError):
        run_comparison(
            tmp_path / "b", n_scenarios=0, scenario_paths=[tmp_path / "nope.yaml"], progress=False
        )
    with pytest.raises(DcmGymError, match="suites"):
        run_comparison(tmp_path / "c", n_scenarios=0, suites="hard", progress=False)


def test_serial_map_is_a_plain_loop():
    results = list(map_ordered(np.negative, [1, 2, 3]))
    assert results == [-1, -2, -3]
