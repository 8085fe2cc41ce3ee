"""dcm_gym among the tools people use with it: rl-zoo3, plain SB3, pickling, workers.

Truths come from outside the code under test: the shipped policy's own ``config.yml`` record,
g(V) recomputed with ``dcm_gym.planning`` from the scenario, the observation rebuilt entry by
entry from the scenario's contacts and rest VRPs, the original environment's own continuation
for its unpickled copies, and threadpoolctl's report from inside a worker process.
"""

from __future__ import annotations

import functools
import multiprocessing
import pickle
import re
import subprocess
import sys
from pathlib import Path

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
import yaml

import dcm_gym
from dcm_gym import planning, scenarios
from dcm_gym.envs import ENV_IDS, build_observation, prepare_scenario
from dcm_gym.envs.observation import CONTACT_SIZE, GLOBAL_SIZE, WAYPOINT_HEAD
from dcm_gym.errors import DcmGymError, InvalidArgumentError, MissingDependencyError

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = "dcm_gym/VrpPlacement-v0"
ONE_STEP_ID = "dcm_gym/VrpPlacementOneStep-v0"
SHIPPED = ROOT / "dcm_gym" / "policies" / "vrp_placement"


def _shipped_record() -> dict:
    return yaml.safe_load((SHIPPED / "config.yml").read_text())


# ----------------------------------------------------------------------------- registration
def test_one_step_id_has_the_shipped_policys_env_settings():
    record = _shipped_record()
    trained = dict(record["env_kwargs"])
    spec = gym.spec(ONE_STEP_ID)
    assert spec.max_episode_steps == trained.pop("max_episode_steps") == 1
    assert spec.kwargs == trained  # scenario, n_scenarios, max_step as trained
    assert set(ENV_IDS) == {ENV_ID, ONE_STEP_ID}
    assert all(env_id in gym.registry for env_id in ENV_IDS)
    env = gym.make(ONE_STEP_ID, scenario="toro_hemisphere")
    np.testing.assert_array_equal(env.unwrapped.max_step, [0.3] * 3)
    _, info = env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
    assert truncated or terminated  # one step per episode


def test_zoo_config_of_the_one_step_id_is_the_shipped_runs_hyperparameters():
    record = _shipped_record()
    shipped = record["hyperparams"][record["env_id"]]
    zoo = yaml.safe_load((ROOT / "configs" / "ppo_one_step.yml").read_text())[ONE_STEP_ID]
    for key in ("n_timesteps",):  # the budget is the zoo's own
        shipped.pop(key), zoo.pop(key)
    assert zoo == shipped
    assert zoo["gamma"] == 0.0


# ----------------------------------------------------------------------------- plain SB3
def _readme_block(marker: str) -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    matching = [block for block in blocks if marker in block]
    assert len(matching) == 1, f"README: expected one python block with {marker!r}"
    return matching[0]


def test_readme_plain_sb3_recipe_gives_g_zero_on_toro(capsys):
    pytest.importorskip("stable_baselines3")
    namespace: dict = {}
    exec(compile(_readme_block("VecNormalize.load"), "README.md", "exec"), namespace)
    info = namespace["info"][0]
    toro = scenarios.load("toro_hemisphere")
    assert planning.cost(info["V"], toro) == 0.0  # recomputed from the scenario
    assert info["g"] == 0.0 and info["g_start"] > 0.4
    # The recipe's normalization matters: raw observations give g of about 0.4.
    model, venv = namespace["model"], namespace["venv"]
    raw_env = gym.make(ONE_STEP_ID, scenario="toro_hemisphere")
    raw_obs, _ = raw_env.reset(seed=0)
    action, _ = model.predict(raw_obs, deterministic=True)
    V_raw = raw_env.unwrapped.waypoints_after(action)
    assert planning.cost(V_raw, toro) > 0.3
    venv.close()


def test_load_shipped_policy_matches_the_plain_recipe():
    pytest.importorskip("stable_baselines3")
    from dcm_gym.training import load_shipped_policy

    policy = load_shipped_policy()
    result = policy.place("toro_hemisphere")
    toro = scenarios.load("toro_hemisphere")
    assert result.certified and result.evaluations == 0
    assert planning.cost(result.V, toro) == 0.0


def test_policy_observes_through_the_public_builder(monkeypatch):
    pytest.importorskip("stable_baselines3")
    import dcm_gym.envs
    from dcm_gym.training import load_shipped_policy

    calls = []
    real = dcm_gym.envs.build_observation

    def spy(scene, V, *args, **kwargs):
        calls.append(np.array(V))
        return real(scene, V, *args, **kwargs)

    monkeypatch.setattr(dcm_gym.envs, "build_observation", spy)
    policy = load_shipped_policy()
    result = policy.place("toro_hemisphere")
    assert result.cost == 0.0
    assert len(calls) == 1
    np.testing.assert_array_equal(calls[0], prepare_scenario("toro_hemisphere").rest)


def test_missing_train_extra_is_a_clear_error(monkeypatch):
    from dcm_gym.training import policy as policy_module

    for module in ("torch", "stable_baselines3"):
        with monkeypatch.context() as patch:
            patch.setitem(sys.modules, module, None)  # the import fails as if not installed
            with pytest.raises(MissingDependencyError) as caught:
                policy_module.load_shipped_policy()
        message = str(caught.value)
        assert 'pip install "dcm_gym[train]"' in message and "load_shipped_policy" in message
        assert isinstance(caught.value, DcmGymError) and isinstance(caught.value, ImportError)
        with monkeypatch.context() as patch:
            patch.setitem(sys.modules, module, None)
            with pytest.raises(MissingDependencyError, match=r"dcm_gym\[train\]"):
                policy_module.load_policy(SHIPPED)


def test_training_entry_points_name_the_train_extra(monkeypatch, tmp_path):
    from dcm_gym.training.imitation import pretrain_policy
    from dcm_gym.training.train import train

    monkeypatch.setitem(sys.modules, "torch", None)
    with pytest.raises(MissingDependencyError, match=r'pip install "dcm_gym\[train\]"'):
        train("ppo", ROOT / "configs" / "ppo.yml", timesteps=8, out=tmp_path)
    with pytest.raises(MissingDependencyError, match=r"pretrain_policy.*dcm_gym\[train\]"):
        pretrain_policy(None, {})


def test_missing_train_extra_via_import_hook(monkeypatch):
    import builtins

    from dcm_gym.training import load_shipped_policy

    real_import = builtins.__import__

    def no_torch(name, *args, **kwargs):
        if name == "torch" or name.startswith("torch."):
            raise ModuleNotFoundError("No module named 'torch'")
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "torch", raising=False)
    monkeypatch.setattr(builtins, "__import__", no_torch)
    with pytest.raises(MissingDependencyError, match=r'pip install "dcm_gym\[train\]"'):
        load_shipped_policy()


# ----------------------------------------------------------------------------- small things
def test_python_dash_m_runs_the_cli():
    done = subprocess.run(
        [sys.executable, "-m", "dcm_gym", "--help"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    for command in ("demo", "train", "evaluate", "baseline", "rollout", "bench"):
        assert command in done.stdout


def test_py_typed_is_shipped_as_package_data():
    from importlib import resources

    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    assert (resources.files("dcm_gym") / "py.typed").is_file()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in project["tool"]["setuptools"]["package-data"]["dcm_gym"]


def test_zoo_extra_lists_what_the_zoo_commands_import():
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    zoo = " ".join(project["project"]["optional-dependencies"]["zoo"])
    for package in ("rl_zoo3", "seaborn", "requests"):
        assert package in zoo
    makefile = (ROOT / "Makefile").read_text()
    install = [line for line in makefile.splitlines() if "pip install" in line and "-e" in line]
    assert install and all("zoo" in line for line in install)


@pytest.mark.parametrize("make", ["gym.make", "class"])
def test_human_render_mode_is_refused_clearly(make):
    if make == "gym.make":

        def build():
            return gym.make(ENV_ID, scenario="toro_hemisphere", render_mode="human")
    else:

        def build():
            return dcm_gym.envs.VrpPlacementEnv(scenario="toro_hemisphere", render_mode="human")

    with pytest.raises(InvalidArgumentError) as caught:
        build()
    message = str(caught.value)
    assert "render_mode" in message and "'rgb_array'" in message and "human" in message
    assert gym.make(ENV_ID, scenario="toro_hemisphere").metadata["render_modes"] == ["rgb_array"]


def test_rgb_array_list_collects_frames():
    env = gym.make(ENV_ID, scenario="toro_hemisphere", render_mode="rgb_array_list")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frames = env.render()
    assert len(frames) == 2 and frames[0].ndim == 3 and frames[0].dtype == np.uint8
    env.close()


@pytest.mark.parametrize(
    "options",
    [
        "junk",
        5,
        ["scenario"],
        {"scenaro": "toro_hemisphere"},
        {"scenario": 5},
        {"scenario": "no_such_scenario"},
        {"V": "abc"},
        {"V": [[0.0, 0.0, 0.9]]},
        {"V": np.full((7, 3), np.nan)},
    ],
    ids=repr,
)
def test_bad_reset_options_name_options(options):
    env = gym.make(ENV_ID, scenario="toro_hemisphere")
    with pytest.raises(DcmGymError, match="options"):
        env.reset(seed=0, options=options)
    obs, _ = env.reset(seed=0, options={})  # the env is still usable
    assert env.observation_space.contains(obs)


# ----------------------------------------------------------------------------- observation
def test_env_observation_equals_the_public_builder_and_the_plain_definition():
    env = gym.make(ENV_ID, scenario="wall_support")
    base = env.unwrapped
    scenario = scenarios.load("wall_support")
    stance_of = np.asarray(scenario.waypoint_stances)
    rest = np.asarray(planning.rest_vrps(scenario))[stance_of]
    n = len(stance_of)
    rng = np.random.default_rng(7)
    for trial in range(4):
        V = rest + rng.uniform(-0.25, 0.25, rest.shape)
        obs, info = env.reset(seed=trial, options={"V": V})
        scene = base.prepared_scenario
        np.testing.assert_array_equal(
            obs, build_observation(scene, V, base.layout, base.region_half_extents)
        )
        np.testing.assert_array_equal(obs, build_observation("wall_support", V))  # defaults
        # The plain definition, entry by entry, from the scenario.
        g = planning.cost(V, scenario)
        assert obs[0] == pytest.approx(g / 12, abs=1e-6)
        assert obs[1] == pytest.approx(n / 12)
        blocks = obs[GLOBAL_SIZE:].reshape(12, WAYPOINT_HEAD + 4 * CONTACT_SIZE)
        np.testing.assert_allclose(blocks[:n, 1:4], (V - rest) / 0.3, atol=1e-6)
        assert blocks[:n, 4].sum() == pytest.approx(n - g, abs=1e-5)
        contacts = blocks[:, WAYPOINT_HEAD:].reshape(12, 4, CONTACT_SIZE)
        for i, stance in enumerate(stance_of):
            for j, contact in enumerate(scenario.stances[stance].contacts):
                expected = np.clip(np.asarray(contact.position) - V[i], -5, 5)
                np.testing.assert_allclose(contacts[i, j, 3:6], expected, atol=1e-6)
                np.testing.assert_allclose(contacts[i, j, 6:9], contact.normal, atol=1e-6)
        assert np.all(blocks[n:] == 0.0)


def test_build_observation_rejects_bad_input():
    with pytest.raises(DcmGymError, match="V"):
        build_observation("toro_hemisphere", np.zeros((3, 3)))
    with pytest.raises(DcmGymError, match="region_half_extents"):
        build_observation("toro_hemisphere", prepare_scenario("toro_hemisphere").rest, None, -1)
    with pytest.raises(DcmGymError, match="scenario"):
        build_observation("training", np.zeros((7, 3)))


# ----------------------------------------------------------------------------- pickling
def _toro():
    return gym.make(ENV_ID, scenario="toro_hemisphere")


def _default():
    return gym.make(ENV_ID)


def _held_out():
    return gym.make(ENV_ID, scenario="held_out", n_scenarios=3)


def _generated_objects():
    items = [scenarios.generate(seed) for seed in (11, 12)] + ["toro_hemisphere"]
    return gym.make(ENV_ID, scenario=items, max_episode_steps=3)


def _wrapped():
    env = gym.make(ONE_STEP_ID, scenario=["toro_hemisphere", "wall_support"])
    env = gym.wrappers.RecordEpisodeStatistics(env)
    return gym.wrappers.NormalizeObservation(env)


def _sb3_monitor():
    from stable_baselines3.common.monitor import Monitor

    return Monitor(gym.make(ENV_ID, scenario="toro_hemisphere", max_episode_steps=4))


FACTORIES = [_toro, _default, _held_out, _generated_objects, _wrapped, _sb3_monitor]


def _run(env, actions, seed=None):
    """Observations, rewards and flags for ``actions``, resetting at episode ends."""
    trace = []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs.copy(), reward, terminated, truncated, info["g"]))
        if terminated or truncated:
            obs, info = env.reset()  # no seed: the env's own random state draws the scene
            trace.append((obs.copy(), info["scenario"]))
    return trace


def _assert_same(trace_a, trace_b):
    assert len(trace_a) == len(trace_b)
    for a, b in zip(trace_a, trace_b, strict=True):
        assert len(a) == len(b)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:] == b[1:]


@pytest.mark.parametrize("dumps", [pickle.dumps, cloudpickle.dumps], ids=["pickle", "cloudpickle"])
@pytest.mark.parametrize("factory", FACTORIES, ids=lambda f: f.__name__.strip("_"))
def test_env_pickles_to_an_identical_continuation(factory, dumps):
    if factory is _sb3_monitor:
        pytest.importorskip("stable_baselines3")
    env = factory()
    fresh = pickle.loads(dumps(env))  # before reset
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1.5, 1.5, (8, *env.action_space.shape)).astype(np.float32)
    obs, _ = env.reset(seed=5)
    obs_fresh, _ = fresh.reset(seed=5)
    np.testing.assert_array_equal(obs, obs_fresh)
    _assert_same(_run(env, actions[:3]), _run(fresh, actions[:3]))
    copy = pickle.loads(dumps(env))  # mid-episode, after several steps
    _assert_same(_run(env, actions[3:]), _run(copy, actions[3:]))
    env.close()


def _continue_elsewhere(payload: bytes, actions: np.ndarray):
    import dcm_gym  # noqa: F401

    env = pickle.loads(payload)
    trace = _run(env, actions)
    return [tuple(np.asarray(x) if i == 0 else x for i, x in enumerate(t)) for t in trace]


def test_unpickled_env_continues_identically_in_another_process():
    scene = scenarios.generate(21)  # a Scenario object: keyed by identity, re-keyed on load
    env = gym.make(ENV_ID, scenario=[scene, "toro_hemisphere"], max_episode_steps=3)
    env.reset(seed=2)
    rng = np.random.default_rng(4)
    env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
    payload = cloudpickle.dumps(env)
    actions = rng.uniform(-1, 1, (6, *env.action_space.shape)).astype(np.float32)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        remote = pool.apply(_continue_elsewhere, (payload, actions))
    _assert_same(_run(env, actions), remote)


# ----------------------------------------------------------------------------- worker threads
class _ThreadReport(gym.Wrapper):
    """Reports the BLAS/OpenMP thread pools of the process the env lives in."""

    def thread_report(self):
        from threadpoolctl import threadpool_info

        return [(info["user_api"], info["num_threads"]) for info in threadpool_info()]


def _reporting_env(env_id=ENV_ID, **kwargs):
    import dcm_gym  # noqa: F401

    return _ThreadReport(gym.make(env_id, **kwargs))


@pytest.fixture
def two_threads_per_pool(monkeypatch):
    """Spawned workers would start two BLAS/OpenMP threads per pool unless limited."""
    for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.setenv(variable, "2")
    monkeypatch.delenv("DCM_GYM_WORKER_THREADS", raising=False)


def _assert_one_thread(report):
    blas = [threads for api, threads in report if api == "blas"]
    assert blas, f"no BLAS library seen in the worker: {report}"
    assert all(threads == 1 for _, threads in report), report


def test_subproc_vec_env_workers_use_one_blas_thread(two_threads_per_pool):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import SubprocVecEnv

    fn = functools.partial(_reporting_env, scenario="toro_hemisphere")
    venv = SubprocVecEnv([fn, fn], start_method="spawn")
    try:
        for report in venv.env_method("thread_report"):
            _assert_one_thread(report)
    finally:
        venv.close()


def test_async_vector_env_workers_use_one_blas_thread(two_threads_per_pool):
    fn = functools.partial(_reporting_env, scenario="toro_hemisphere")
    envs = gym.vector.AsyncVectorEnv([fn, fn], context="spawn")
    try:
        envs.reset(seed=0)
        for report in envs.call("thread_report"):
            _assert_one_thread(report)
    finally:
        envs.close()


def test_worker_limit_is_not_applied_in_the_main_process(monkeypatch):
    import threadpoolctl

    from dcm_gym.envs import limit_worker_threads

    calls = []
    monkeypatch.setattr(threadpoolctl, "threadpool_limits", lambda **kw: calls.append(kw))
    env = gym.make(ENV_ID, scenario="toro_hemisphere")
    env.reset(seed=0)
    pickle.loads(pickle.dumps(env))
    assert calls == []  # the user's own process keeps its thread settings
    assert limit_worker_threads(force=True) and calls == [{"limits": 1}]


# ----------------------------------------------------------------------------- rl-zoo3
def _python(*args: str, cwd: Path) -> str:
    done = subprocess.run(
        [sys.executable, *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
        env={**__import__("os").environ, "OPENBLAS_NUM_THREADS": "1"},
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return done.stdout


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [ENV_ID, ONE_STEP_ID])
def test_readme_zoo_train_and_enjoy_commands(env_id, tmp_path):
    pytest.importorskip("rl_zoo3")
    from stable_baselines3 import PPO

    logs = tmp_path / "logs"
    kwargs = ["--env-kwargs", "scenario:'toro_hemisphere'"]
    common = ["--algo", "ppo", "--env", env_id, "--gym-packages", "dcm_gym"]
    config = "ppo_one_step.yml" if env_id == ONE_STEP_ID else "ppo.yml"
    _python(
        "-m", "rl_zoo3.train", *common, "-conf", str(ROOT / "configs" / config),
        "-f", str(logs), "-n", "512", "--eval-freq", "-1", *kwargs, cwd=tmp_path,
    )  # fmt: skip
    folder = logs / "ppo" / f"{env_id.replace('/', '-')}_1"
    model = PPO.load(folder / f"{env_id.replace('/', '-')}.zip", device="cpu")
    assert model.gamma == (0.0 if env_id == ONE_STEP_ID else 0.9)
    assert (folder / env_id.replace("/", "-") / "vecnormalize.pkl").is_file()
    out = _python(
        "-m", "rl_zoo3.enjoy", *common, "-f", str(logs), "--no-render", "-n", "20", *kwargs,
        cwd=tmp_path,
    )  # fmt: skip
    rewards = [float(x) for x in re.findall(r"Episode Reward: (-?[\d.]+)", out)]
    steps = gym.spec(env_id).max_episode_steps
    # A sum of -g(V) in [-7, 0] (toro's 7 waypoints) per step; -7.0 is g of the worst V.
    assert rewards and all(-7.0 * steps <= r <= 0.0 for r in rewards)


@pytest.mark.slow
def test_readme_multiprocessing_block_runs(tmp_path):
    pytest.importorskip("stable_baselines3")
    script = tmp_path / "vector_envs.py"
    script.write_text(_readme_block("SubprocVecEnv"))
    out = _python(str(script), cwd=tmp_path)
    assert "(4, 494) (4, 494)" in out
