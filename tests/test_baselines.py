"""RL baselines tool: tiny runs of every method, checked against SB3's and the logs' own numbers.

Truths: ``num_timesteps`` of the saved models read back by SB3 itself (and SB3's rule that PPO
trains whole rollouts of ``n_steps`` per env), the Monitor CSVs read with the csv module, the
parameters of the 0-step checkpoint the trainer wrote after behaviour cloning, and the per-scene
rows of ``results.json`` (the tables must be their means and medians).
"""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from dcm_gym.errors import InvalidArgumentError  # noqa: E402
from dcm_gym.training.baselines import parse_overrides, run_baselines  # noqa: E402
from dcm_gym.training.imitation import collect_demonstrations  # noqa: E402

SCENES = ["toro_hemisphere", "wall_support", "flat_walk"]
OVERRIDES = {
    "env_kwargs": {"n_scenarios": 4},
    "eval_env_kwargs": {"n_scenarios": 2},
    "eval_freq": 64,
    "n_eval_episodes": 2,
    "checkpoint_freq": 0,
    "pretrain": {"epochs": 20, "certified_only": False, "mirror": True},
    "hyperparams": {"ent_coef": 0.0123},
}
BUDGETS = {"ppo": 100, "sac": 40, "bc+ppo": 100}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("baselines")
    demos = root / "demos.npz"
    collect_demonstrations([8, 17], {"max_step": 0.3}, max_evaluations=30, out=demos, progress=0)
    return run_baselines(
        root / "out",
        methods=("ppo", "sac", "bc", "bc+ppo"),
        budgets=BUDGETS,
        suites=(),
        scenario_paths=SCENES,
        demonstrations=[demos],
        n_envs=1,
        experiment_overrides=OVERRIDES,
        progress=False,
    )


def _sb3_steps(policy_dir):
    from stable_baselines3 import PPO, SAC

    record = yaml.safe_load((Path(policy_dir) / "config.yml").read_text())
    algorithm = {"ppo": PPO, "sac": SAC}[record["algo"]]
    return algorithm.load(Path(policy_dir) / "model.zip", device="cpu").num_timesteps


def test_env_steps_are_those_sb3_trained(report):
    methods = report["methods"]
    for method, info in methods.items():
        assert info["env_steps"] == _sb3_steps(info["policy_dir"]), method
    # PPO trains whole rollouts: n_steps (64 in ppo.yml, 128 in shipped.yml) x 1 env.
    assert methods["ppo"]["env_steps"] == math.ceil(100 / 64) * 64 == 128
    assert methods["bc+ppo"]["env_steps"] == 128
    assert methods["sac"]["env_steps"] == 40
    assert methods["bc"]["env_steps"] == 0
    for method in ("ppo", "sac", "bc+ppo"):
        record = yaml.safe_load((Path(methods[method]["run_dir"]) / "config.yml").read_text())
        assert methods[method]["learn_seconds"] == pytest.approx(record["train_seconds"], abs=0.01)
        assert methods[method]["budget_requested"] == BUDGETS[method]
    pretrain = yaml.safe_load((Path(methods["bc+ppo"]["run_dir"]) / "config.yml").read_text())
    assert methods["bc"]["wall_seconds"] == pytest.approx(pretrain["pretrain"]["seconds"])
    assert methods["bc+ppo"]["wall_seconds"] == pytest.approx(
        pretrain["pretrain"]["seconds"] + methods["bc+ppo"]["learn_seconds"]
    )


def test_overrides_reach_the_trained_models_and_keep_the_files_other_keys(report):
    # SB3's own record of each model: the override's entropy coefficient, and rl_only.yml's
    # gamma 0 kept beside it (configs/ppo.yml and sac.yml say 0.9).
    from stable_baselines3 import PPO

    model = PPO.load(Path(report["methods"]["ppo"]["policy_dir"]) / "model.zip", device="cpu")
    assert model.ent_coef == 0.0123 and model.gamma == 0.0
    written = yaml.safe_load((Path(report["out_dir"]) / "experiments" / "ppo.yml").read_text())
    assert written["env_kwargs"] == {
        "scenario": "training",
        "n_scenarios": 4,
        "max_episode_steps": 1,
        "max_step": 0.3,
    }
    assert report["overrides"]["hyperparams"] == {"ent_coef": 0.0123}


def test_set_strings_become_nested_overrides():
    items = [
        "env_kwargs.n_scenarios=1000",
        "hyperparams.learning_rate=3e-4",
        "hyperparams.clip_range=-2",
        "hyperparams.policy_kwargs=dict(net_arch=[64, 64])",
        "eval_freq=5000",
        "eval_env_kwargs.scenario = held_out",
    ]
    assert parse_overrides(items) == {
        "env_kwargs": {"n_scenarios": 1000},
        "hyperparams": {
            "learning_rate": 3e-4,
            "clip_range": -2,
            "policy_kwargs": "dict(net_arch=[64, 64])",
        },
        "eval_freq": 5000,
        "eval_env_kwargs": {"scenario": "held_out"},
    }
    assert parse_overrides([]) == {}
    for bad in (
        ["n_scenarios"],
        ["=3"],
        ["eval_freq="],
        ["env.n_scenarios=3"],
        ["env_kwargs.=3"],
        ["env_kwargs.a.b=3"],
        ["eval_freq=1", "eval_freq=2"],
        ["env_kwargs=3"],
        ["eval_freq=[1"],
        ["hyperparams.learning_rate=.nan"],
    ):
        with pytest.raises(InvalidArgumentError, match="set"):
            parse_overrides(bad)


def test_bc_is_the_pretrained_checkpoint_not_the_fine_tuned_model(report):
    from stable_baselines3 import PPO

    bc, tuned = report["methods"]["bc"], report["methods"]["bc+ppo"]
    run = Path(tuned["run_dir"])
    checkpoint = PPO.load(run / "checkpoints" / "model_0_steps.zip", device="cpu")
    bc_model = PPO.load(Path(bc["policy_dir"]) / "model.zip", device="cpu")
    final = PPO.load(run / "model.zip", device="cpu")
    reference = checkpoint.policy.state_dict()
    for key, value in bc_model.policy.state_dict().items():
        assert np.array_equal(value.numpy(), reference[key].numpy()), key
    assert any(
        not np.array_equal(value.numpy(), reference[key].numpy())
        for key, value in final.policy.state_dict().items()
    )


def test_tables_and_json_are_the_rows(report):
    stored = json.loads((Path(report["out_dir"]) / "results.json").read_text())
    rows = stored["rows"]
    table = (Path(report["out_dir"]) / "table_user.md").read_text()
    lines = {line.split("|")[1].strip(): line for line in table.splitlines() if line[:2] == "| "}
    for method, info in stored["methods"].items():
        mine = [r["g"] for r in rows if r["baseline"] == method and r["group"] == "user"]
        assert sorted(r["scenario"] for r in rows if r["baseline"] == method) == sorted(SCENES)
        stats = info["groups"]["user"]
        assert stats["mean_g"] == pytest.approx(np.mean(mine))
        assert stats["median_g"] == pytest.approx(np.median(mine))
        cells = [c.strip() for c in lines[info["label"]].split("|")[1:-1]]
        assert int(cells[1]) == info["env_steps"]
        assert float(cells[3]) == pytest.approx(np.mean(mine), abs=5e-5)
        assert float(cells[4]) == pytest.approx(np.median(mine), abs=5e-5)
        assert int(cells[5]) == len(mine)
    assert (Path(report["out_dir"]) / "learning_curves.png").stat().st_size > 0


def test_learning_curve_is_the_monitor_log(report):
    for method in ("ppo", "sac", "bc+ppo"):
        info = report["methods"][method]
        (path,) = sorted((Path(info["run_dir"]) / "monitor").glob("*.monitor.csv"))
        lines = path.read_text().splitlines()[1:]  # the first line is Monitor's JSON header
        records = list(csv.DictReader(lines))
        curve = info["curve"]
        assert curve["train_return"] == pytest.approx([float(r["r"]) for r in records])
        assert curve["train_steps"] == pytest.approx(
            np.cumsum([int(r["l"]) for r in records]).tolist()
        )
        # one-step episodes: every env step ended an episode
        assert curve["train_steps"][-1] == info["env_steps"]
    with np.load(Path(report["methods"]["ppo"]["run_dir"]) / "eval" / "evaluations.npz") as data:
        assert report["methods"]["ppo"]["curve"]["eval_steps"] == data["timesteps"].tolist()
    assert report["methods"]["bc"]["curve"]["eval_steps"] == [0.0]


def test_bad_arguments_are_refused(tmp_path):
    with pytest.raises(InvalidArgumentError, match="methods"):
        run_baselines(tmp_path, methods=("dqn",), suites=("standard",))
    with pytest.raises(InvalidArgumentError, match="budgets"):
        run_baselines(tmp_path, methods=("ppo",), budgets={"ppo": 0}, suites=("standard",))
    with pytest.raises(InvalidArgumentError, match="budgets"):
        run_baselines(tmp_path, methods=("ppo",), budgets={"dqn": 5}, suites=("standard",))
    with pytest.raises(InvalidArgumentError, match="scenario_paths"):
        run_baselines(tmp_path, methods=("ppo",), suites=())
    with pytest.raises(InvalidArgumentError, match="demonstrations"):
        run_baselines(
            tmp_path, methods=("bc",), suites=("standard",), demonstrations=[tmp_path / "x.npz"]
        )


def test_rollout_column_counts_the_rolled_out_rows(tmp_path):
    pytest.importorskip("pybullet")
    import yaml

    from dcm_gym import scenarios

    # toro_hemisphere on icy 60-degree slopes (friction 0.05 on every contact, the feet
    # tilted): no contact wrench holds the robot up, so no waypoints walk there, and the
    # cell's numerator (successes) differs from its denominator (rollouts)
    data = yaml.safe_load((scenarios.data_dir() / "toro_hemisphere.yaml").read_text())
    for contact in data["contacts"].values():
        contact["friction"] = 0.05
        if contact["kind"] == "foot":
            contact["normal"] = [0.866, 0.0, 0.5]
    data["name"] = "toro_on_ice"
    ice_path = tmp_path / "ice.yaml"
    ice_path.write_text(yaml.safe_dump(data))
    scenes = ["toro_hemisphere", str(ice_path), "wall_support"]
    report = run_baselines(
        tmp_path / "out",
        methods=("sac",),
        budgets={"sac": 20},
        suites=(),
        scenario_paths=scenes,
        n_envs=1,
        rollouts=True,
        rollout_limit=2,
        experiment_overrides={**OVERRIDES, "eval_freq": 0},
        progress=False,
        figures=False,
    )
    rows = json.loads((tmp_path / "out" / "results.json").read_text())["rows"]
    rolled = [r for r in rows if "rollout_success" in r]
    assert [r["scenario"] for r in rolled] == ["toro_hemisphere", "toro_on_ice"]
    successes = sum(bool(r["rollout_success"]) for r in rolled)
    assert 0 < successes < 2, "expected toro_hemisphere to walk and the icy copy not to"
    table = (tmp_path / "out" / "table_user.md").read_text()
    (line,) = [row for row in table.splitlines() if row.startswith("| SAC")]
    assert line.split("|")[-2].strip() == f"{successes}/2"
    assert report["methods"]["sac"]["curve"]["eval_steps"] == []
