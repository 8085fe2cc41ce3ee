"""Agent hyperparameters in rl-zoo3 YAML format, and experiment settings.

Agent files (``configs/ppo.yml``, ``configs/sac.yml``) follow rl-baselines3-zoo's
``hyperparams/<algo>.yml``: a mapping from env id to its settings, so that
``rl_zoo3 train --algo ppo --env dcm_gym/VrpPlacement-v0 --gym-packages dcm_gym -conf
configs/ppo.yml`` reads them unchanged::

    dcm_gym/VrpPlacement-v0:
      n_envs: 4                       # parallel environments
      n_timesteps: !!float 1e5        # training budget
      policy: 'MlpPolicy'
      normalize: "dict(norm_obs=True, norm_reward=False)"   # or true / false
      learning_rate: lin_3e-4         # "lin_<x>": linear schedule from x to 0
      policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"
      monitor_kwargs: "dict(info_keywords=('is_success', 'g'))"
      ...                             # any other key goes to the SB3 algorithm constructor

rl-zoo3 evaluates the string values with ``eval``; :func:`parse_python_literal` accepts the
same ``dict(...)`` / list / tuple / number / string forms and the activation names
(``nn.ReLU``, ``nn.Tanh``, ...) without running arbitrary code.

Experiment files (``configs/experiments/*.yml``) hold what rl-zoo3 takes on its command line:
the environment keyword arguments for training and evaluation and the callback settings.
"""

from __future__ import annotations

import ast
import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dcm_gym._validation import short
from dcm_gym._yaml import load_file
from dcm_gym.errors import ConfigError

__all__ = [
    "ENV_ID",
    "ALGOS",
    "AgentConfig",
    "ExperimentConfig",
    "load_agent_config",
    "load_experiment_config",
    "parse_python_literal",
    "linear_schedule",
]

ENV_ID = "dcm_gym/VrpPlacement-v0"
ALGOS = ("ppo", "sac")

_SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
_UNSUPPORTED = ("env_wrapper", "vec_env_wrapper", "callback", "frame_stack", "replay_buffer_class")
_ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")


@dataclass
class AgentConfig:
    """Parsed rl-zoo3 hyperparameters of one env id.

    Attributes:
        env_id: the env id key the settings were read from.
        n_timesteps: training budget in environment steps (all envs together).
        policy: SB3 policy name (``"MlpPolicy"``).
        n_envs: number of parallel environments.
        normalize: wrap the env in ``VecNormalize``.
        normalize_kwargs: keyword arguments of ``VecNormalize`` (``norm_obs``, ``norm_reward``...).
        monitor_kwargs: keyword arguments of SB3's ``Monitor``.
        hyperparams: remaining keyword arguments of the algorithm constructor, with
            ``policy_kwargs`` parsed and schedules still as written (see :meth:`model_kwargs`).
        raw: the settings exactly as read (saved next to trained models).
    """

    env_id: str
    n_timesteps: int
    policy: str
    n_envs: int = 1
    normalize: bool = False
    normalize_kwargs: dict[str, Any] = field(default_factory=dict)
    monitor_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)

    def model_kwargs(self) -> dict[str, Any]:
        """Constructor keyword arguments for the SB3 algorithm (schedules as callables)."""
        kwargs = copy.deepcopy(self.hyperparams)
        for key in _SCHEDULE_KEYS:
            value = kwargs.get(key)
            if isinstance(value, str):
                kwargs[key] = linear_schedule(_schedule_start(key, value))
        if isinstance(kwargs.get("train_freq"), list):
            kwargs["train_freq"] = tuple(kwargs["train_freq"])
        policy_kwargs = kwargs.get("policy_kwargs")
        if isinstance(policy_kwargs, dict) and "activation_fn" in policy_kwargs:
            policy_kwargs["activation_fn"] = _activation(policy_kwargs["activation_fn"])
        return kwargs


@dataclass
class ExperimentConfig:
    """Experiment settings: environment arguments and callbacks.

    Attributes:
        env_kwargs: keyword arguments of ``gymnasium.make`` for the training environments
            (``max_episode_steps`` included).
        eval_env_kwargs: the same for the ``EvalCallback`` environment.
        eval_freq: environment steps between evaluations (all envs together); 0 disables.
        n_eval_episodes: episodes per evaluation.
        checkpoint_freq: environment steps between checkpoints; 0 disables.
        vec_env: ``"dummy"`` or ``"subproc"``.
        hyperparams: overrides of the agent file's hyperparameters (rl-zoo3's
            ``--hyperparams key:value`` on the command line), e.g. ``{gamma: 0.0}``.
        pretrain: behaviour cloning before RL (:mod:`dcm_gym.training.imitation`), a mapping
            with ``demonstrations`` (``.npz`` paths or glob patterns, relative to the working
            directory) and optional ``epochs``, ``batch_size``, ``learning_rate``,
            ``weight_decay``, ``replay`` (SAC: also put the demonstrations in the replay
            buffer), ``mirror`` (add the demonstrations' mirror images, see
            ``mirror_demonstrations``) and ``certified_only`` (drop targets the certificate
            rejects); empty: none.
        raw: the settings exactly as read.
    """

    env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_freq: int = 0
    n_eval_episodes: int = 10
    checkpoint_freq: int = 0
    vec_env: str = "dummy"
    hyperparams: dict[str, Any] = field(default_factory=dict)
    pretrain: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)


_PRETRAIN_KEYS = {
    "demonstrations",
    "epochs",
    "batch_size",
    "learning_rate",
    "weight_decay",
    "replay",
    "mirror",
    "certified_only",
}


def load_agent_config(
    path: str | Path, env_id: str = ENV_ID, overrides: dict[str, Any] | None = None
) -> AgentConfig:
    """Read the rl-zoo3 hyperparameters of ``env_id`` from a YAML file.

    Args:
        path: the YAML file (``configs/ppo.yml``).
        env_id: the top-level key to read.
        overrides: values replacing the file's (rl-zoo3's ``--hyperparams``); recorded in
            ``raw`` as used.

    Returns:
        The parsed :class:`AgentConfig`.

    Raises:
        ConfigError: missing file, YAML syntax error, missing env id, missing or invalid
            ``n_timesteps`` / ``policy`` / ``n_envs`` / ``normalize``, an unsupported rl-zoo3 key,
            or an unparsable ``policy_kwargs`` string. The message names the file and key.
    """
    where = str(path)
    document = _read_yaml(path)
    if env_id not in document:
        raise ConfigError(
            f"{where}: no settings for env id {env_id!r} (top-level keys: {sorted(document)})"
        )
    settings = document[env_id]
    if not isinstance(settings, dict):
        raise ConfigError(f"{where}: {env_id}: expected a mapping of hyperparameters")
    settings = {**settings, **(overrides or {})}
    raw = copy.deepcopy(settings)
    for key in _UNSUPPORTED:
        if key in settings:
            raise ConfigError(f"{where}: {env_id}.{key}: not supported by dcm_gym's trainer")
    n_timesteps = _integer(where, env_id, "n_timesteps", settings.pop("n_timesteps", None), 1)
    n_envs = _integer(where, env_id, "n_envs", settings.pop("n_envs", 1), 1)
    policy = settings.pop("policy", None)
    if not isinstance(policy, str) or not policy:
        raise ConfigError(f"{where}: {env_id}.policy: expected a policy name such as 'MlpPolicy'")
    normalize, normalize_kwargs = _normalization(where, env_id, settings.pop("normalize", False))
    if normalize and "gamma" in settings:
        normalize_kwargs.setdefault("gamma", settings["gamma"])
    monitor_kwargs = settings.pop("monitor_kwargs", {})
    if isinstance(monitor_kwargs, str):
        monitor_kwargs = parse_python_literal(monitor_kwargs, f"{where}: {env_id}.monitor_kwargs")
    if not isinstance(monitor_kwargs, dict):
        raise ConfigError(f"{where}: {env_id}.monitor_kwargs: expected a mapping")
    if isinstance(settings.get("policy_kwargs"), str):
        settings["policy_kwargs"] = parse_python_literal(
            settings["policy_kwargs"], f"{where}: {env_id}.policy_kwargs"
        )
    for key in _SCHEDULE_KEYS:
        if isinstance(settings.get(key), str):
            _schedule_start(f"{where}: {env_id}.{key}", settings[key])
    return AgentConfig(
        env_id=env_id,
        n_timesteps=n_timesteps,
        policy=policy,
        n_envs=n_envs,
        normalize=normalize,
        normalize_kwargs=normalize_kwargs,
        monitor_kwargs=monitor_kwargs,
        hyperparams=settings,
        raw=raw,
    )


def load_experiment_config(path: str | Path | None) -> ExperimentConfig:
    """Read experiment settings (``configs/experiments/*.yml``); ``None`` gives the defaults.

    Raises:
        ConfigError: missing file, YAML error, unknown key or a value of the wrong type.
    """
    if path is None:
        return ExperimentConfig()
    where = str(path)
    document = _read_yaml(path)
    known = {f for f in ExperimentConfig.__dataclass_fields__ if f != "raw"}
    unknown = set(document) - known
    if unknown:
        raise ConfigError(f"{where}: unknown keys {sorted(unknown)}; expected {sorted(known)}")
    for key in ("env_kwargs", "eval_env_kwargs", "hyperparams", "pretrain"):
        if key in document and not isinstance(document[key], dict):
            raise ConfigError(f"{where}: {key}: expected a mapping")
    pretrain = document.get("pretrain") or {}
    if pretrain:
        unknown = set(pretrain) - _PRETRAIN_KEYS
        if unknown:
            raise ConfigError(
                f"{where}: pretrain: unknown keys {sorted(unknown)}; expected "
                f"{sorted(_PRETRAIN_KEYS)}"
            )
        files = pretrain.get("demonstrations")
        if isinstance(files, str):
            files = [files]
        if not files or not all(isinstance(f, str) for f in files):
            raise ConfigError(f"{where}: pretrain: demonstrations: expected file paths")
        for key in ("epochs", "batch_size"):
            if key in pretrain:
                _integer(where, "pretrain", key, pretrain[key], 1)
        for key, low in (("learning_rate", 0.0), ("weight_decay", None)):
            value = pretrain.get(key, 1.0)
            if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
                raise ConfigError(f"{where}: pretrain: {key}: expected a number >= 0")
            if low is not None and value <= low:
                raise ConfigError(f"{where}: pretrain: {key}: expected a number > {low}")
        for key in ("replay", "mirror", "certified_only"):
            if not isinstance(pretrain.get(key, False), bool):
                raise ConfigError(f"{where}: pretrain: {key}: expected true or false")
    for key in ("eval_freq", "n_eval_episodes", "checkpoint_freq"):
        if key in document:
            _integer(where, "experiment", key, document[key], 0)
    if document.get("vec_env", "dummy") not in ("dummy", "subproc"):
        raise ConfigError(f"{where}: vec_env: expected 'dummy' or 'subproc'")
    return ExperimentConfig(**document, raw=copy.deepcopy(document))


def parse_python_literal(text: str, where: str = "value") -> Any:
    """Parse the Python-expression strings rl-zoo3 evaluates, without ``eval``.

    Accepts literals, lists, tuples, dicts, ``dict(key=value, ...)`` and activation names
    ``nn.<Name>`` / ``th.nn.<Name>`` (kept as strings, resolved by
    :meth:`AgentConfig.model_kwargs`).

    Raises:
        ConfigError: anything else (the message names ``where``).
    """
    try:
        tree = ast.parse(text.strip(), mode="eval")
        return _literal(tree.body)
    except (SyntaxError, ValueError) as exc:
        raise ConfigError(f"{where}: cannot parse {short(text)} ({exc})") from None


def linear_schedule(initial_value: float):
    """rl-zoo3's ``lin_<x>``: a schedule from ``x`` at the start to 0 at the end of training."""
    start = float(initial_value)

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


def _literal(node: ast.AST) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return -_literal(node.operand)
    if isinstance(node, ast.List):
        return [_literal(e) for e in node.elts]
    if isinstance(node, ast.Tuple):
        return tuple(_literal(e) for e in node.elts)
    if isinstance(node, ast.Dict):
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values, strict=True)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ValueError("dict(...) takes keyword arguments only")
        return {kw.arg: _literal(kw.value) for kw in node.keywords}
    if isinstance(node, ast.Attribute):
        name = ast.unparse(node)
        if node.attr in _ACTIVATIONS and name in (f"nn.{node.attr}", f"th.nn.{node.attr}"):
            return f"nn.{node.attr}"
    raise ValueError(f"unsupported expression {ast.unparse(node)!r}")


def _activation(value: Any):
    if not isinstance(value, str):
        return value
    from torch import nn

    name = value.split(".")[-1]
    if name not in _ACTIVATIONS:
        raise ConfigError(f"policy_kwargs.activation_fn: unknown activation {short(value)}")
    return getattr(nn, name)


def _schedule_start(where: str, value: str) -> float:
    kind, _, number = value.partition("_")
    try:
        start = float(number)
    except ValueError:
        start = None
    if kind != "lin" or start is None:
        raise ConfigError(
            f"{where}: expected a number or 'lin_<initial value>', got {short(value)}"
        )
    return start


def _normalization(where: str, env_id: str, value: Any) -> tuple[bool, dict[str, Any]]:
    if isinstance(value, bool):
        return value, {}
    if isinstance(value, str):
        value = parse_python_literal(value, f"{where}: {env_id}.normalize")
    if isinstance(value, dict):
        allowed = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
        unknown = set(value) - allowed
        if unknown:
            raise ConfigError(f"{where}: {env_id}.normalize: unknown keys {sorted(unknown)}")
        return True, dict(value)
    raise ConfigError(
        f"{where}: {env_id}.normalize: expected true/false or 'dict(norm_obs=..., ...)'"
    )


def _integer(where: str, env_id: str, key: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: {env_id}.{key}: expected a number, got {short(value)}")
    if float(value) != int(value) or int(value) < low:
        raise ConfigError(
            f"{where}: {env_id}.{key}: expected an integer >= {low}, got {short(value)}"
        )
    return int(value)


def _read_yaml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    document = load_file(path, ConfigError, what="config file")  # bounded: a user's file
    if not isinstance(document, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return document
