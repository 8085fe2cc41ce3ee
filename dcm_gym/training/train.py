"""Train SB3 PPO or SAC on ``dcm_gym/VrpPlacement-v0`` from rl-zoo3 YAML.

A run folder receives everything needed to reuse or audit the policy::

    model.zip            final SB3 model
    vecnormalize.pkl     VecNormalize statistics (when the config normalizes)
    config.yml           algo, seed, commit, budget, hyperparameters and env settings used
    monitor/             SB3 Monitor CSVs of the training envs (training curves)
    tb/                  tensorboard logs
    checkpoints/         snapshots (model + VecNormalize), each written atomically
    eval/                EvalCallback results (evaluations.npz), best_model.zip and the
                         VecNormalize statistics it was evaluated with (best_vecnormalize.pkl)
"""

from __future__ import annotations

import datetime as _dt
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from dcm_gym._atomic import write_text
from dcm_gym.errors import ConfigError, InvalidArgumentError
from dcm_gym.training.config import (
    ALGOS,
    ENV_ID,
    AgentConfig,
    ExperimentConfig,
    load_agent_config,
    load_experiment_config,
)

#: VecNormalize statistics saved beside EvalCallback's best_model.zip (in ``eval/``).
BEST_NORMALIZER = "best_vecnormalize.pkl"

__all__ = ["TrainingRun", "train", "make_env", "git_commit"]


@dataclass(frozen=True)
class TrainingRun:
    """Where a training run wrote its outputs.

    Attributes:
        run_dir: the run folder.
        model_path: final model (``model.zip``).
        vecnormalize_path: VecNormalize statistics, or None when not normalizing.
        config_path: the recorded settings (``config.yml``).
        timesteps: environment steps trained.
        seconds: wall time of ``model.learn``.
    """

    run_dir: Path
    model_path: Path
    vecnormalize_path: Path | None
    config_path: Path
    timesteps: int
    seconds: float


def make_env(env_id: str = ENV_ID, **kwargs: Any):
    """Create one environment with ``gymnasium.make`` (importable by subprocess workers).

    ``max_episode_steps`` in ``kwargs`` sets the TimeLimit; other keys go to the environment.
    """
    import gymnasium as gym

    import dcm_gym  # noqa: F401  (registers the environments in worker processes)

    return gym.make(env_id, **kwargs)


def train(
    algo: str,
    config: str | Path,
    *,
    timesteps: int | None = None,
    seed: int = 0,
    out: str | Path | None = None,
    experiment: str | Path | None = None,
    n_envs: int | None = None,
    vec_env: str | None = None,
    progress_bar: bool = True,
    verbose: int = 0,
    device: str = "cpu",
    torch_threads: int | None = 1,
    overwrite: bool = False,
) -> TrainingRun:
    """Train an agent and save model, normalization statistics and the settings used.

    Args:
        algo: ``"ppo"`` or ``"sac"``.
        config: rl-zoo3 YAML with the hyperparameters (``configs/ppo.yml``).
        timesteps: training budget in environment steps; default the config's ``n_timesteps``.
        seed: seed of the algorithm, the networks and the environments.
        out: run folder; default ``runs/train-<UTC time>``.
        experiment: experiment YAML (``configs/experiments/*.yml``): env arguments and callbacks.
        n_envs: overrides the config's ``n_envs``.
        vec_env: ``"dummy"`` or ``"subproc"``; overrides the experiment's ``vec_env``.
        progress_bar: show SB3's progress bar.
        verbose: SB3 verbosity.
        device: torch device.
        torch_threads: ``torch.set_num_threads`` for this process (default 1: the networks
            are small, and more threads only contend with the environments); None leaves it.
        overwrite: empty and reuse ``out`` when it holds an earlier run (else a non-empty
            ``out`` is refused, before any training).

    Returns:
        The :class:`TrainingRun`.

    Raises:
        InvalidArgumentError: unknown algo, non-positive timesteps or n_envs, or an ``out``
            that is a file or a non-empty folder (without ``overwrite``).
        ConfigError: malformed config or experiment file.
    """
    from dcm_gym.training.policy import require_train_extra

    require_train_extra("dcm_gym.training.train")  # a clear error naming the train extra
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    from dcm_gym.runs import check_out_folder, finish_run, make_run_dir
    from dcm_gym.training.checkpoints import (
        AtomicCheckpointCallback,
        SaveNormalizerOnBest,
        save_model,
        save_normalizer,
    )

    algo = str(algo).lower()
    if algo not in ALGOS:
        raise InvalidArgumentError(f"algo: expected one of {ALGOS}, got {algo!r}")
    settings = load_experiment_config(experiment)
    agent = load_agent_config(config, overrides=settings.hyperparams)
    budget = agent.n_timesteps if timesteps is None else int(timesteps)
    if budget < 1:
        raise InvalidArgumentError(f"timesteps: must be >= 1, got {timesteps}")
    count = agent.n_envs if n_envs is None else int(n_envs)
    if count < 1:
        raise InvalidArgumentError(f"n_envs: must be >= 1, got {n_envs}")
    vec_kind = settings.vec_env if vec_env is None else vec_env
    if vec_kind not in ("dummy", "subproc"):
        raise InvalidArgumentError(f"vec_env: expected 'dummy' or 'subproc', got {vec_kind!r}")
    vec_cls = SubprocVecEnv if vec_kind == "subproc" else DummyVecEnv
    check_out_folder(out, overwrite=overwrite)

    if torch_threads is not None:
        import torch

        torch.set_num_threads(int(torch_threads))
    run_dir = make_run_dir("train", out, overwrite=overwrite)
    commit = git_commit()  # the code the run starts with (the tree may change while it runs)
    set_random_seed(seed)
    env = make_vec_env(
        make_env,
        n_envs=count,
        seed=seed,
        env_kwargs={"env_id": agent.env_id, **settings.env_kwargs},
        monitor_dir=str(run_dir / "monitor"),
        monitor_kwargs=agent.monitor_kwargs or None,
        vec_env_cls=vec_cls,
    )
    if agent.normalize:
        env = VecNormalize(env, **agent.normalize_kwargs)

    callbacks = []
    if settings.checkpoint_freq > 0:
        callbacks.append(
            AtomicCheckpointCallback(
                save_freq=max(settings.checkpoint_freq // count, 1),
                save_path=str(run_dir / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=agent.normalize,
            )
        )
    if settings.eval_freq > 0:
        eval_kwargs = settings.eval_env_kwargs or settings.env_kwargs
        eval_env = make_vec_env(
            make_env,
            n_envs=1,
            seed=seed + 10_000,
            env_kwargs={"env_id": agent.env_id, **eval_kwargs},
        )
        if agent.normalize:
            eval_env = VecNormalize(
                eval_env, **{**agent.normalize_kwargs, "training": False, "norm_reward": False}
            )
        evaluator = _make_pretrained_eval_callback() if settings.pretrain else EvalCallback
        callbacks.append(
            evaluator(
                eval_env,
                n_eval_episodes=settings.n_eval_episodes,
                eval_freq=max(settings.eval_freq // count, 1),
                log_path=str(run_dir / "eval"),
                best_model_save_path=str(run_dir / "eval"),
                callback_on_new_best=SaveNormalizerOnBest(run_dir / "eval" / BEST_NORMALIZER),
                deterministic=True,
                verbose=verbose,
            )
        )

    algorithm = PPO if algo == "ppo" else SAC
    try:
        model = algorithm(
            agent.policy,
            env,
            seed=seed,
            tensorboard_log=str(run_dir / "tb"),
            verbose=verbose,
            device=device,
            **agent.model_kwargs(),
        )
    except TypeError as exc:
        env.close()
        raise ConfigError(
            f"{config}: {agent.env_id}: invalid {algo} hyperparameter ({exc})"
        ) from None
    pretrained = None
    if settings.pretrain:
        pretrained = _pretrain(model, env if agent.normalize else None, settings, run_dir, seed)
    start = time.perf_counter()
    model.learn(
        total_timesteps=budget, callback=callbacks, progress_bar=progress_bar, tb_log_name=algo
    )
    seconds = time.perf_counter() - start

    model_path = run_dir / "model.zip"
    save_model(model, model_path)
    vecnormalize_path = None
    if agent.normalize:
        vecnormalize_path = run_dir / "vecnormalize.pkl"
        save_normalizer(env, vecnormalize_path)
    config_path = run_dir / "config.yml"
    _write_record(
        config_path,
        algo,
        agent,
        settings,
        config,
        experiment,
        seed,
        budget,
        count,
        seconds,
        commit,
        pretrained,
    )
    env.close()
    for callback in callbacks:
        if isinstance(callback, EvalCallback):
            callback.eval_env.close()
    finish_run(run_dir)  # last: the COMPLETE marker lists every file of the run
    return TrainingRun(
        run_dir=run_dir,
        model_path=model_path,
        vecnormalize_path=vecnormalize_path,
        config_path=config_path,
        timesteps=budget,
        seconds=seconds,
    )


def _make_pretrained_eval_callback():
    from stable_baselines3.common.callbacks import EvalCallback

    class PretrainedEvalCallback(EvalCallback):
        """``EvalCallback`` that also evaluates at timestep 0, the pretrained policy."""

        def _on_training_start(self) -> None:
            super()._on_training_start()
            self._on_step()  # n_calls is 0 here, so EvalCallback evaluates and logs step 0

    return PretrainedEvalCallback


def _pretrain(model, normalizer, settings: ExperimentConfig, run_dir: Path, seed: int) -> dict:
    """Behaviour cloning on the experiment's demonstrations before ``learn``.

    Saves the pretrained policy as the 0-step checkpoint (``checkpoints/model_0_steps.zip``
    and its VecNormalize statistics), so it can be compared with and exported like any other.
    With ``certified_only: true`` only demonstrations whose target passed the certificate
    (worst margin <= 0, so g = 0) are kept. With ``replay: true`` (SAC), the demonstrations
    also enter the replay buffer as one-step transitions with their reward ``-g`` of the
    target.
    """
    import glob

    import numpy as np

    from dcm_gym.training.imitation import (
        load_demonstrations,
        mirror_demonstrations,
        pretrain_policy,
    )

    options = dict(settings.pretrain)
    patterns = options["demonstrations"]
    patterns = [patterns] if isinstance(patterns, str) else list(patterns)
    files = sorted({f for p in patterns for f in (glob.glob(p) or [p])})
    demonstrations = load_demonstrations(files)
    collected = int(len(demonstrations["seeds"]))
    if options.get("certified_only", False):  # targets whose hulls are all feasible
        keep = demonstrations["margins"] <= 0.0
        demonstrations = {key: value[keep] for key, value in demonstrations.items()}
    if options.get("mirror", False):
        layout = model.get_env().get_attr("layout", indices=[0])[0]
        demonstrations = mirror_demonstrations(demonstrations, layout)
    start = time.perf_counter()
    losses = pretrain_policy(
        model,
        demonstrations,
        normalizer=normalizer,
        epochs=int(options.get("epochs", 300)),
        batch_size=int(options.get("batch_size", 64)),
        learning_rate=float(options.get("learning_rate", 1e-3)),
        weight_decay=float(options.get("weight_decay", 0.0)),
        seed=seed,
    )
    seconds = time.perf_counter() - start
    replayed = 0
    if options.get("replay", False) and hasattr(model, "replay_buffer"):
        observations = demonstrations["observations"]
        for obs, action, cost in zip(
            observations, demonstrations["actions"], demonstrations["costs"], strict=True
        ):
            model.replay_buffer.add(
                obs[None],
                obs[None],
                action[None],
                np.array([-float(cost)], dtype=np.float32),
                np.array([True]),
                [{}],
            )
            replayed += 1
    from dcm_gym.training.checkpoints import save_model, save_normalizer

    checkpoints = run_dir / "checkpoints"
    checkpoints.mkdir(parents=True, exist_ok=True)
    save_model(model, checkpoints / "model_0_steps.zip")
    if normalizer is not None:
        save_normalizer(normalizer, checkpoints / "model_vecnormalize_0_steps.pkl")
    return {
        "files": [str(f) for f in files],
        "collected": collected,
        "n_demonstrations": int(len(demonstrations["seeds"])),
        "seeds": [int(demonstrations["seeds"].min()), int(demonstrations["seeds"].max())],
        "epochs": len(losses),
        "final_loss": float(losses[-1]),
        "seconds": round(seconds, 2),
        "replayed": replayed,
    }


def git_commit(cwd: str | Path | None = None) -> str:
    """Commit hash of the working tree (suffixed ``-dirty`` with local changes), or ``unknown``."""
    where = Path(__file__).resolve().parent if cwd is None else Path(cwd)
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=where,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return f"{commit}-dirty" if dirty else commit


def _write_record(
    path: Path,
    algo: str,
    agent: AgentConfig,
    settings: ExperimentConfig,
    config: str | Path,
    experiment: str | Path | None,
    seed: int,
    budget: int,
    n_envs: int,
    seconds: float,
    commit: str,
    pretrained: dict | None = None,
) -> None:
    import gymnasium
    import stable_baselines3
    import torch

    import dcm_gym

    record = {
        "algo": algo,
        "env_id": agent.env_id,
        "seed": int(seed),
        "timesteps": int(budget),
        "n_envs": int(n_envs),
        "train_seconds": round(float(seconds), 2),
        "commit": commit,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "command": (
            f"dcm-gym train --algo {algo} --config {config} --timesteps {budget} --seed {seed}"
            + (f" --experiment {experiment}" if experiment is not None else "")
        ),
        "agent_config_file": str(config),
        "experiment_file": None if experiment is None else str(experiment),
        "hyperparams": {agent.env_id: agent.raw},
        "experiment": settings.raw,
        "env_kwargs": dict(settings.env_kwargs),
        "versions": {
            "dcm_gym": dcm_gym.__version__,
            "gymnasium": str(gymnasium.__version__),
            "stable_baselines3": str(stable_baselines3.__version__),
            "torch": str(torch.__version__),
        },
    }
    if pretrained is not None:
        record["pretrain"] = pretrained
    write_text(path, yaml.safe_dump(record, sort_keys=False))
