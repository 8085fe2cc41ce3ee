"""Tests of the rl-zoo3 config loader, the training and evaluation commands (tiny budgets)."""

from __future__ import annotations

import csv
import inspect
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dcm_gym import planning, scenarios
from dcm_gym.cli import app
from dcm_gym.errors import ConfigError
from dcm_gym.training import load_agent_config, load_experiment_config, load_policy
from dcm_gym.training.config import ENV_ID, linear_schedule, parse_python_literal

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "experiments" / "smoke.yml"
runner = CliRunner()


# ----------------------------------------------------------------------------- config files
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_shipped_configs_follow_rl_zoo3_format(algo):
    from stable_baselines3 import PPO, SAC

    path = ROOT / "configs" / f"{algo}.yml"
    document = yaml.safe_load(path.read_text())
    assert list(document) == [ENV_ID]  # keyed by env id, as rl-zoo3 looks it up
    agent = load_agent_config(path)
    assert agent.n_timesteps >= 1000 and agent.policy == "MlpPolicy"
    accepted = set(inspect.signature((PPO if algo == "ppo" else SAC).__init__).parameters)
    assert set(agent.hyperparams) <= accepted, set(agent.hyperparams) - accepted
    kwargs = agent.model_kwargs()
    assert callable(kwargs["learning_rate"]) or isinstance(kwargs["learning_rate"], float)


@pytest.mark.parametrize("name", ["default", "smoke", "shipped", "shipped_long", "rl_only"])
def test_experiment_files_load(name):
    settings = load_experiment_config(ROOT / "configs" / "experiments" / f"{name}.yml")
    assert settings.vec_env in ("dummy", "subproc")
    assert "max_episode_steps" in settings.env_kwargs


def test_python_literal_strings_as_rl_zoo3_writes_them():
    parsed = parse_python_literal(
        "dict(log_std_init=-2, net_arch=dict(pi=[64, 64], vf=[32]), activation_fn=nn.ReLU)"
    )
    assert parsed == {
        "log_std_init": -2,
        "net_arch": {"pi": [64, 64], "vf": [32]},
        "activation_fn": "nn.ReLU",
    }
    assert parse_python_literal("dict(info_keywords=('is_success',))") == {
        "info_keywords": ("is_success",)
    }
    assert parse_python_literal("{'a': [1, 2.5]}") == {"a": [1, 2.5]}


def test_linear_schedule_and_activation_resolution(tmp_path):
    from torch import nn

    schedule = linear_schedule(3e-4)
    assert schedule(1.0) == pytest.approx(3e-4) and schedule(0.5) == pytest.approx(1.5e-4)
    path = tmp_path / "ppo.yml"
    path.write_text(
        f"{ENV_ID}:\n  n_timesteps: 1000\n  policy: MlpPolicy\n  learning_rate: lin_0.001\n"
        '  policy_kwargs: "dict(activation_fn=nn.Tanh)"\n  normalize: true\n  gamma: 0.5\n'
    )
    agent = load_agent_config(path)
    kwargs = agent.model_kwargs()
    assert kwargs["learning_rate"](0.25) == pytest.approx(0.00025)
    assert kwargs["policy_kwargs"]["activation_fn"] is nn.Tanh
    assert agent.normalize and agent.normalize_kwargs == {"gamma": 0.5}
    overridden = load_agent_config(path, overrides={"gamma": 0.0})
    assert overridden.hyperparams["gamma"] == 0.0 and overridden.raw["gamma"] == 0.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("{ not yaml: [", "not valid YAML"),
        ("- a list\n", "mapping at the top level"),
        ("Other-v0:\n  n_timesteps: 10\n  policy: MlpPolicy\n", "no settings for env id"),
        (f"{ENV_ID}:\n  policy: MlpPolicy\n", "n_timesteps"),
        (f"{ENV_ID}:\n  n_timesteps: -5\n  policy: MlpPolicy\n", "n_timesteps"),
        (f"{ENV_ID}:\n  n_timesteps: 10\n", "policy"),
        (f"{ENV_ID}:\n  n_timesteps: 10\n  policy: MlpPolicy\n  normalize: 3\n", "normalize"),
        (
            f"{ENV_ID}:\n  n_timesteps: 10\n  policy: MlpPolicy\n"
            "  policy_kwargs: \"__import__('os').system('true')\"\n",
            "policy_kwargs",
        ),
        (
            f"{ENV_ID}:\n  n_timesteps: 10\n  policy: MlpPolicy\n  learning_rate: exp_0.1\n",
            "learning_rate",
        ),
        (f"{ENV_ID}:\n  n_timesteps: 10\n  policy: MlpPolicy\n  env_wrapper: x\n", "env_wrapper"),
    ],
)
def test_malformed_agent_config_is_a_clear_error(tmp_path, text, match):
    path = tmp_path / "bad.yml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_agent_config(path)


def test_malformed_experiment_config_and_missing_file(tmp_path):
    path = tmp_path / "exp.yml"
    path.write_text("env_kwargs: {scenario: toro_hemisphere}\nevaluation_freq: 10\n")
    with pytest.raises(ConfigError, match="evaluation_freq"):
        load_experiment_config(path)
    path.write_text("env_kwargs: [1, 2]\n")
    with pytest.raises(ConfigError, match="env_kwargs"):
        load_experiment_config(path)
    with pytest.raises(ConfigError, match="not found"):
        load_agent_config(tmp_path / "missing.yml")


def test_train_command_reports_malformed_config(tmp_path):
    bad = tmp_path / "bad.yml"
    bad.write_text(f"{ENV_ID}:\n  policy: MlpPolicy\n")
    result = runner.invoke(app, ["train", "--config", str(bad), "--out", str(tmp_path / "run")])
    assert result.exit_code == 2
    assert "n_timesteps" in result.output


# ----------------------------------------------------------------------------- smoke runs
@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ppo")
    args = ["train", "--algo", "ppo", "--config", str(ROOT / "configs" / "ppo.yml")]
    args += ["--timesteps", "512", "--seed", "3", "--out", str(out), "--n-envs", "2"]
    args += ["--experiment", str(SMOKE), "--no-progress"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return out


def test_ppo_training_saves_model_stats_config_and_logs(ppo_run):
    for name in ("model.zip", "vecnormalize.pkl", "config.yml"):
        assert (ppo_run / name).is_file(), name
    assert len(list((ppo_run / "monitor").glob("*.monitor.csv"))) == 2
    assert list((ppo_run / "checkpoints").glob("*.zip"))
    assert (ppo_run / "eval" / "evaluations.npz").is_file()
    assert list((ppo_run / "tb").rglob("events.out.tfevents.*"))
    record = yaml.safe_load((ppo_run / "config.yml").read_text())
    assert record["algo"] == "ppo" and record["seed"] == 3 and record["timesteps"] == 512
    assert record["hyperparams"][ENV_ID]["policy"] == "MlpPolicy"
    assert record["env_kwargs"]["scenario"] == "toro_hemisphere" and record["commit"]


def test_sac_training_from_its_config(tmp_path):
    from dcm_gym.training import train

    run = train(
        "sac",
        ROOT / "configs" / "sac.yml",
        timesteps=300,
        seed=1,
        out=tmp_path,
        experiment=SMOKE,
        progress_bar=False,
    )
    assert run.model_path.is_file() and run.vecnormalize_path.is_file()
    policy = load_policy(tmp_path)
    assert policy.record["algo"] == "sac"


def test_saved_model_loads_and_places_waypoints(ppo_run):
    toro = scenarios.load("toro_hemisphere")
    policy = load_policy(ppo_run)
    assert policy.max_episode_steps == 5  # from the smoke experiment
    result = policy.place(toro)
    rest = planning.initial_waypoints(toro)
    assert result.V.shape == rest.shape and np.all(np.abs(result.V - rest) <= 0.3 + 1e-9)
    assert result.cost == pytest.approx(planning.cost(result.V, toro))
    assert result.cost <= result.initial_cost == pytest.approx(planning.cost(rest, toro))
    assert result.steps == len(result.history) <= 5
    again = policy.place(toro)  # deterministic policy, deterministic env
    np.testing.assert_array_equal(again.V, result.V)


def test_load_policy_rejects_folders_without_model(tmp_path):
    with pytest.raises(ConfigError, match="model.zip"):
        load_policy(tmp_path)


def test_evaluate_command_on_two_scenarios(ppo_run, tmp_path):
    out = tmp_path / "eval"
    args = ["evaluate", "--policy", str(ppo_run), "--n-scenarios", "1", "--out", str(out)]
    args += ["--nm-iterations", "3", "--refine-iterations", "2", "--no-progress"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    with (out / "results.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert {r["scenario"] for r in rows} == {"toro_hemisphere", "random-1000000"}
    methods = {"rest", "nelder_mead", "cmaes", "margin_descent", "policy", "policy+nm"}
    methods |= {"policy+descent"}
    assert {r["method"] for r in rows} == methods and len(rows) == 14
    for name in {r["scenario"] for r in rows}:
        mine = [r for r in rows if r["scenario"] == name]
        best = min(float(r["g"]) for r in mine)
        assert {r["method"] for r in mine if r["best"] == "True"} == {
            r["method"] for r in mine if float(r["g"]) <= best + 1e-9
        }
        rest = next(float(r["g"]) for r in mine if r["method"] == "rest")
        assert all(float(r["g"]) <= rest + 1e-12 for r in mine)  # all start at V_ini
    summary = json.loads((out / "summary.json").read_text())
    assert summary["policy"]["n"] == 1 and summary["policy"]["toro_g"] is not None
    table = (out / "table.md").read_text()
    assert "Nelder-Mead" in table and "policy + Nelder-Mead" in table
    assert "margin descent" in table and "policy + margin descent" in table
    for figure in ("g_bar.png", "g_vs_time.png", "training_curves.png"):
        assert (out / figure).stat().st_size > 1000, figure


def test_shipped_policy_loads():
    from dcm_gym.training import load_shipped_policy, shipped_policy_path

    if not (shipped_policy_path() / "model.zip").is_file():
        pytest.skip("no policy shipped in this checkout")
    policy = load_shipped_policy()
    record = policy.record
    assert record["commit"] and record["seed"] is not None and record["timesteps"] > 0
    obs, _ = policy.make_env("toro_hemisphere").reset(seed=0)
    action = policy.act(obs)
    assert action.shape == (36,) and np.all(np.abs(action) <= 1.0)


def test_export_policy_best_final_and_missing_checkpoint(ppo_run, tmp_path):
    from dcm_gym.training import export_policy

    data = np.load(ppo_run / "eval" / "evaluations.npz")
    expected = int(data["timesteps"][int(np.argmax(data["results"].mean(axis=1)))])
    best = export_policy(ppo_run, tmp_path / "best")
    record = yaml.safe_load((best / "config.yml").read_text())
    assert record["selected_checkpoint"] == expected and "EvalCallback" in record["selection"]
    assert (best / "vecnormalize.pkl").is_file() and list((best / "monitor").glob("*.csv"))
    assert load_policy(best).record["seed"] == 3
    final = export_policy(ppo_run, tmp_path / "final", checkpoint="final")
    assert (final / "model.zip").read_bytes() == (ppo_run / "model.zip").read_bytes()
    with pytest.raises(ConfigError, match="no model"):
        export_policy(ppo_run, tmp_path / "missing", checkpoint=12345)


def test_best_model_has_the_normalizer_it_was_evaluated_with(ppo_run):
    # SB3's CheckpointCallback saved the training env's statistics at the same step as the
    # evaluation that set the best mean reward (both fire every 100 steps): they must match.
    # With this seed the best (400 steps) is not the last evaluation (500).
    import pickle

    data = np.load(ppo_run / "eval" / "evaluations.npz")
    step = int(data["timesteps"][int(np.argmax(data["results"].mean(axis=1)))])
    assert (ppo_run / "eval" / "best_model.zip").is_file()
    with open(ppo_run / "eval" / "best_vecnormalize.pkl", "rb") as handle:
        best = pickle.load(handle)
    checkpoint = ppo_run / "checkpoints" / f"model_vecnormalize_{step}_steps.pkl"
    with open(checkpoint, "rb") as handle:
        reference = pickle.load(handle)
    final = pickle.loads((ppo_run / "vecnormalize.pkl").read_bytes())
    assert best.obs_rms.count == reference.obs_rms.count != final.obs_rms.count
    np.testing.assert_array_equal(best.obs_rms.mean, reference.obs_rms.mean)
    np.testing.assert_array_equal(best.obs_rms.var, reference.obs_rms.var)


def test_export_policy_interrupted_leaves_no_partial_file(ppo_run, tmp_path, monkeypatch):
    """A copy that dies half-way (disk full) leaves no partial file and no config.yml."""
    import shutil

    import dcm_gym.training.policy as policy_module
    from dcm_gym.training import export_policy

    real = shutil.copyfile
    calls = []

    def dying(source, target, *args, **kwargs):
        calls.append(target)
        if len(calls) == 2:  # the second file: half written, then the disk is full
            Path(target).write_bytes(b"partial")
            raise OSError(28, "No space left on device")
        return real(source, target, *args, **kwargs)

    monkeypatch.setattr(policy_module.shutil, "copyfile", dying)
    with pytest.raises(OSError, match="No space"):
        export_policy(ppo_run, tmp_path / "out", checkpoint="final")
    left = [p for p in (tmp_path / "out").rglob("*") if p.is_file()]
    assert len(calls) == 2
    assert all(p.read_bytes() != b"partial" for p in left), left
    assert not (tmp_path / "out" / "config.yml").exists()
    assert [p.name for p in left] == ["model.zip"]  # the one finished copy, complete


# ----------------------------------------------------------------------------- pretraining
def test_pretrain_settings_are_checked(tmp_path):
    path = tmp_path / "exp.yml"
    cases = {
        "pretrain: {demos: x.npz}\n": "unknown keys",
        "pretrain: {epochs: 3}\n": "demonstrations",
        "pretrain: {demonstrations: x.npz, epochs: 0}\n": "epochs",
        "pretrain: {demonstrations: x.npz, learning_rate: -1}\n": "learning_rate",
        "pretrain: {demonstrations: x.npz, mirror: 1}\n": "mirror",
        "pretrain: {demonstrations: x.npz, weight_decay: -1}\n": "weight_decay",
    }
    for text, match in cases.items():
        path.write_text(text)
        with pytest.raises(ConfigError, match=match):
            load_experiment_config(path)
    shipped = load_experiment_config(ROOT / "configs" / "experiments" / "shipped.yml")
    assert shipped.pretrain["mirror"] is True and shipped.env_kwargs["max_episode_steps"] == 1


@pytest.fixture(scope="module")
def pretrained_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pretrained")
    demos = folder / "demos.npz"
    result = runner.invoke(
        app,
        ["demonstrations", "--count", "1", "--seed", "8", "--max-evaluations", "60"]
        + ["--workers", "1", "--out", str(demos), "--no-progress"],
    )
    assert result.exit_code == 0, result.output
    experiment = folder / "exp.yml"
    one_step = "{scenario: training, n_scenarios: 1, max_episode_steps: 1, max_step: 0.3}"
    experiment.write_text(
        f"env_kwargs: {one_step}\neval_env_kwargs: {one_step}\n"
        "hyperparams: {gamma: 0.0, learning_starts: 0}\n"
        f"pretrain: {{demonstrations: '{demos}', epochs: 20, mirror: true, replay: true}}\n"
        "eval_freq: 10\nn_eval_episodes: 1\ncheckpoint_freq: 10\n"
    )
    from dcm_gym.training import train

    run = train(
        "sac",
        ROOT / "configs" / "sac.yml",
        timesteps=20,
        seed=0,
        out=folder / "run",
        experiment=experiment,
        progress_bar=False,
    )
    return run.run_dir


def test_pretraining_run_records_and_evaluates_step_zero(pretrained_run):
    record = yaml.safe_load((pretrained_run / "config.yml").read_text())
    assert record["pretrain"]["n_demonstrations"] == 2  # one scenario and its mirror image
    assert record["pretrain"]["collected"] == 1
    assert record["pretrain"]["replayed"] == 2 and record["pretrain"]["epochs"] == 20
    assert (pretrained_run / "checkpoints" / "model_0_steps.zip").is_file()
    data = np.load(pretrained_run / "eval" / "evaluations.npz")
    assert list(data["timesteps"]) == [0, 10, 20]


def test_one_step_placement_with_and_without_the_check(pretrained_run):
    from dcm_gym.training import export_policy

    policy = load_policy(export_policy(pretrained_run, pretrained_run / "exported", checkpoint=0))
    assert policy.max_episode_steps == 1
    for scenario in [scenarios.load("toro_hemisphere"), scenarios.generate(8)]:
        checked = policy.place(scenario)
        raw = policy.place(scenario, check=False)
        np.testing.assert_array_equal(raw.V, checked.final_V)  # the same proposal
        assert raw.cost == pytest.approx(planning.cost(raw.V, scenario), abs=1e-12)
        assert checked.cost == pytest.approx(planning.cost(checked.V, scenario), abs=1e-12)
        assert checked.cost <= checked.initial_cost
        assert checked.cost == min(raw.cost, checked.initial_cost)
        assert checked.evaluations == (0 if checked.certified else 1)
        assert checked.certified == (raw.cost == 0.0)


def test_demonstrations_command_collects_family_training_scenes(tmp_path):
    out = tmp_path / "families.npz"
    args = ["demonstrations", "--count", "0", "--families", "ramp", "--families", "stairs_up"]
    args += ["--n-family", "2", "--family-seed", "3", "--max-evaluations", "20"]
    result = runner.invoke(app, args + ["--workers", "1", "--out", str(out), "--no-progress"])
    assert result.exit_code == 0, result.output
    with np.load(out) as data:
        names = data["names"].tolist()
    assert names == ["ramp-3", "ramp-4", "stairs_up-3", "stairs_up-4"]
    # the suites' family seeds are held out: refused, naming the scene
    elsewhere = ["--out", str(tmp_path / "refused.npz")]  # not the default file of a checkout
    held = runner.invoke(
        app,
        ["demonstrations", "--count", "0", "--families", "all", "--family-seed", "1000000"]
        + elsewhere,
    )
    assert held.exit_code == 2 and "turning_walk-1000000" in held.output
    assert "not in a training split" in held.output
    unknown = runner.invoke(
        app, ["demonstrations", "--count", "0", "--families", "bogus"] + elsewhere
    )
    assert unknown.exit_code == 2 and "family: unknown 'bogus'" in unknown.output


def test_refinements_keep_their_proposals_step():
    """policy+nm and policy+descent carry the policy's own step s and certification (the
    share of its proposal kept), the same as the policy placement run alone."""
    from dcm_gym.training import shipped_policy_path

    if not (shipped_policy_path() / "model.zip").is_file():
        pytest.skip("no policy shipped in this checkout")
    for name in ("toro_hemisphere", "flat_walk"):
        scene = planning.prepare(scenarios.load(name))
        alone = planning.place(scene, "policy")
        assert 0.0 <= alone.details["step"] <= 1.0
        for method in ("policy+nm", "policy+descent"):
            refined = planning.place(scene, method)
            assert refined.details["step"] == alone.details["step"], (name, method)
            assert refined.details["proposal_certified"] == alone.details["proposal_certified"]
            assert refined.details["policy_g"] == alone.g
