import atexit
import os
import shutil
import tempfile

# one BLAS thread per test process, before numpy loads: pytest -n 2 runs two processes on the
# 2 cores, and OpenBLAS's second thread then stalls (a 0.05 ms product took ~16 ms), which the
# time-budget tests of the planner see as a search overrunning its deadline
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import matplotlib  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")
# the per-user scene cache on disk stays out of the suite; tests of it (and the env, process
# pool and Ray tests with the cache on) take the ``disk_cache`` fixture, a folder in tmp_path
os.environ.setdefault("DCM_GYM_DISK_CACHE", "0")
os.environ.pop("DCM_GYM_CACHE_MAX_MB", None)
# stable-baselines3 makes an (empty) tempdir/SB3-<time> folder for every model whose logger has
# no folder, as the tests' small models have: one folder per test process instead, removed at
# its exit (each suite run used to leave about ten folders in /tmp)
_SB3_LOGDIR = tempfile.mkdtemp(prefix="dcm_gym-tests-sb3-")
os.environ.setdefault("SB3_LOGDIR", _SB3_LOGDIR)
atexit.register(shutil.rmtree, _SB3_LOGDIR, ignore_errors=True)


@pytest.fixture
def disk_cache(tmp_path, monkeypatch):
    """The disk scene cache on, in ``tmp_path / "scenes"``; the memory cache empty around it.

    Worker processes started inside the test inherit the setting (environment variables).
    """
    from dcm_gym.planning import scene, scene_cache

    monkeypatch.setenv(scene_cache.ENV_DIR, str(tmp_path))
    monkeypatch.setenv(scene_cache.ENV_SWITCH, "1")
    monkeypatch.delenv(scene_cache.ENV_MAX_MB, raising=False)
    scene.clear_cache()
    yield tmp_path / "scenes"
    scene.clear_cache()
