"""Demonstrations for the VRP placement policy: margin-optimal placements as target actions.

RL on ``-g(V)`` alone sees a count that is flat almost everywhere; the shipped policy is
therefore first fitted to *demonstrations* and then fine-tuned with SAC on the usual reward
(:func:`dcm_gym.training.train` with ``demonstrations=``). A demonstration is one training
scenario's first observation in the one-step environment (the policy's input) paired with the
action that moves ``V_ini`` to the margin-optimal placement of
:func:`dcm_gym.planning.robust.robust_placement`, whose hulls are feasible with room to spare,
so that a close enough prediction is still feasible.

Demonstrations are stored as ``.npz`` (``observations``, ``actions``, ``margins``, ``costs``,
``seeds``, ``names``) and collected only from training splits: generator seeds below
``HELD_OUT_SEED_START`` and scenario variants with seeds below ``VARIANT_HELD_OUT_START``.
"""

from __future__ import annotations

import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dcm_gym._atomic import atomic_path
from dcm_gym._validation import clip
from dcm_gym.errors import ConfigError, InvalidArgumentError

__all__ = [
    "collect_demonstrations",
    "collect_demonstrations_parallel",
    "check_demonstrations_out",
    "demonstrations_path",
    "load_demonstrations",
    "mirror_demonstrations",
    "pretrain_policy",
]

_KEYS = ("observations", "actions", "margins", "costs", "seeds")  # required in a file
_ALL_KEYS = _KEYS + ("names",)  # ``names`` is filled in for files written without it


def collect_demonstrations(
    seeds: Sequence,
    env_kwargs: dict[str, Any] | None = None,
    *,
    max_evaluations: int = 1000,
    out: str | Path | None = None,
    progress: bool = True,
    overwrite: bool = False,
) -> dict[str, np.ndarray]:
    """Margin-optimal target actions for training scenarios.

    Args:
        seeds: generator seeds of the training split, and/or Scenario objects (for example
            training variants of :func:`dcm_gym.scenarios.variants.variants`).
        env_kwargs: :class:`VrpPlacementEnv` arguments of the policy (``max_step`` must be at
            least ``region_half_extents`` so that one step reaches the whole box).
        max_evaluations: margin evaluations of each :func:`robust_placement`.
        out: optional file to write, :func:`demonstrations_path` of it (``.npz`` appended
            when missing), atomically (a temporary file, then a rename); checked before any
            work.
        progress: show a tqdm bar.
        overwrite: replace an existing file ``out`` (else it is refused).

    Returns:
        ``observations`` (k, obs), ``actions`` (k, act) in [-1, 1], ``margins`` (k,) the worst
        margin reached, ``costs`` (k,) g of the target, ``seeds`` (k,) (-1 for a Scenario
        given as such) and ``names`` (k,) the scenario names.

    Raises:
        InvalidArgumentError: nothing to collect, a held-out seed or scenario, a step too
            short for the box, or an ``out`` that is a folder or an existing file (without
            ``overwrite``).
    """
    from tqdm.auto import tqdm

    from dcm_gym import scenarios
    from dcm_gym.envs.vrp_placement import VrpPlacementEnv
    from dcm_gym.planning.robust import robust_placement

    items = check_training_items(seeds)
    if out is not None:
        check_demonstrations_out(out, overwrite=overwrite)
    kwargs = _env_kwargs(env_kwargs)
    env = VrpPlacementEnv(scenario="toro_hemisphere", **kwargs)
    _check_step(env)
    generator_kwargs = kwargs.get("generator_kwargs") or {}
    rows: dict[str, list] = {key: [] for key in _ALL_KEYS}
    for item in tqdm(items, desc="demonstrations", disable=not progress):
        if isinstance(item, int):
            scenario = scenarios.generate(item, **generator_kwargs)
        else:
            scenario = item
        observation, _ = env.reset(options={"scenario": scenario})
        entry = env.prepared_scenario
        placement = robust_placement(
            scenario,
            entry.rest,
            region=float(np.min(env.region_half_extents)),
            max_evaluations=max_evaluations,
            cost_model=entry.cost_model,
        )
        action = np.zeros(env.action_space.shape, dtype=np.float32)
        n = entry.rest.shape[0]
        action[: 3 * n] = ((placement.V - entry.rest) / env.max_step).ravel()
        rows["observations"].append(observation)
        rows["actions"].append(np.clip(action, -1.0, 1.0))
        rows["margins"].append(float(np.max(placement.margins)))
        rows["costs"].append(placement.cost)
        rows["seeds"].append(item if isinstance(item, int) else -1)
        rows["names"].append(str(scenario.name))
    env.close()
    data = {
        "observations": np.asarray(rows["observations"], dtype=np.float32),
        "actions": np.asarray(rows["actions"], dtype=np.float32),
        "margins": np.asarray(rows["margins"], dtype=np.float64),
        "costs": np.asarray(rows["costs"], dtype=np.float64),
        "seeds": np.asarray(rows["seeds"], dtype=np.int64),
        "names": np.asarray(rows["names"], dtype=str),
    }
    _save(data, out)
    return data


def check_training_items(seeds: Sequence) -> list:
    """``seeds`` as a list of ints and Scenarios, every one of them in a training split.

    Called before any work is handed to workers, so that the first held-out item named in an
    error is always the first one in ``seeds`` (not whichever worker's chunk failed first).

    Raises:
        InvalidArgumentError: nothing to collect, or a held-out seed or scenario (the first).
    """
    from dcm_gym import scenarios
    from dcm_gym.scenarios.variants import VARIANT_HELD_OUT_START

    items = [s if isinstance(s, scenarios.Scenario) else int(s) for s in seeds]
    if not items:
        raise InvalidArgumentError("seeds: at least one training seed or scenario is needed")
    for item in items:
        if isinstance(item, int):
            held_out = item >= scenarios.HELD_OUT_SEED_START or item < 0
        else:
            limit = VARIANT_HELD_OUT_START if "~" in item.name else scenarios.HELD_OUT_SEED_START
            held_out = item.seed is not None and item.seed >= limit
        if held_out:
            raise InvalidArgumentError(
                f"seeds: {item if isinstance(item, int) else item.name!r} is not in a training "
                f"split (generator seeds [0, {scenarios.HELD_OUT_SEED_START}), variant seeds "
                f"[0, {VARIANT_HELD_OUT_START}))"
            )
    return items


def _env_kwargs(env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The policy's env arguments without those that choose scenes or episode lengths."""
    kwargs = dict(env_kwargs or {})
    for key in ("max_episode_steps", "scenario", "n_scenarios", "split_seed"):
        kwargs.pop(key, None)
    return kwargs


def _check_step(env) -> None:
    """Refuse a policy env whose one step cannot reach the whole box."""
    if np.any(env.max_step < env.region_half_extents):
        raise InvalidArgumentError(
            "env_kwargs: max_step must be >= region_half_extents for one-step demonstrations, "
            f"got {env.max_step.tolist()} < {env.region_half_extents.tolist()}"
        )


def demonstrations_path(out: str | Path) -> Path:
    """The file a demonstrations ``out`` names.

    ``out`` itself when it ends with ``.npz``, else ``out`` with ``.npz`` appended (the name
    :func:`numpy.savez` would give it); the commands report this path.
    """
    path = Path(out)
    return path if path.name.endswith(".npz") else path.with_name(path.name + ".npz")


def check_demonstrations_out(out: str | Path, *, overwrite: bool = False) -> Path:
    """Refuse an ``out`` that is a folder, or an existing file without ``overwrite``.

    Returns:
        :func:`demonstrations_path` of ``out``, the file that will be written.

    Raises:
        InvalidArgumentError: as described.
    """
    given = Path(out)
    path = demonstrations_path(given)
    if given.is_dir() or path.is_dir():
        folder = given if given.is_dir() else path
        raise InvalidArgumentError(
            f"out: {clip(folder)} is a folder; give a file name such as "
            f"{clip(folder / 'demonstrations.npz')}"
        )
    if path.exists() and not overwrite:
        raise InvalidArgumentError(
            f"out: {clip(path)} exists; pass --overwrite (overwrite=True) to replace it"
        )
    return path


def _save(data: dict[str, np.ndarray], out: str | Path | None) -> None:
    """Write the arrays to :func:`demonstrations_path` of ``out`` atomically."""
    if out is not None:
        with atomic_path(demonstrations_path(out)) as temporary:
            np.savez_compressed(temporary, **data)


def collect_demonstrations_parallel(
    seeds: Sequence[int],
    env_kwargs: dict[str, Any] | None = None,
    *,
    max_evaluations: int = 1000,
    workers: int = 2,
    chunk_size: int = 10,
    out: str | Path | None = None,
    progress: bool = True,
    ray_address: str | None = None,
    overwrite: bool = False,
) -> dict[str, np.ndarray]:
    """:func:`collect_demonstrations` split over ``workers`` processes or Ray (same result).

    The seeds are handed out in chunks of ``chunk_size``
    (:func:`dcm_gym.parallel.map_ordered`); the result keeps the seeds' order and equals a
    serial run's, since every demonstration depends only on its seed.

    Args:
        seeds: as :func:`collect_demonstrations`.
        env_kwargs: as :func:`collect_demonstrations`.
        max_evaluations: as :func:`collect_demonstrations`.
        out: as :func:`collect_demonstrations`.
        progress: as :func:`collect_demonstrations`.
        workers: worker processes, or the CPUs of a local Ray (``ray_address="local"``).
        chunk_size: seeds per job.
        ray_address: None (local processes), ``"local"``, ``"auto"`` or a ``ray://`` address.
        overwrite: as :func:`collect_demonstrations`.

    Raises:
        InvalidArgumentError: as :func:`collect_demonstrations`, ``workers < 1``,
            ``chunk_size < 1`` or a bad ``ray_address``.
    """
    from functools import partial

    from tqdm.auto import tqdm

    from dcm_gym.envs.vrp_placement import VrpPlacementEnv
    from dcm_gym.parallel import check_parallel_arguments, map_ordered

    workers, ray_address = check_parallel_arguments(workers, ray_address)
    if int(chunk_size) < 1:
        raise InvalidArgumentError(f"chunk_size: must be >= 1, got {chunk_size}")
    # the whole input is checked here, before any worker starts: errors are deterministic
    seeds = check_training_items(seeds)
    if out is not None:
        check_demonstrations_out(out, overwrite=overwrite)
    if ray_address is None and (workers == 1 or len(seeds) < 2):
        return collect_demonstrations(
            seeds,
            env_kwargs,
            max_evaluations=max_evaluations,
            out=out,
            progress=progress,
            overwrite=overwrite,
        )
    check_env = VrpPlacementEnv(scenario="toro_hemisphere", **_env_kwargs(env_kwargs))
    _check_step(check_env)
    check_env.close()
    step = int(chunk_size)
    chunks = [seeds[k : k + step] for k in range(0, len(seeds), step)]
    job = partial(
        collect_demonstrations,
        env_kwargs=env_kwargs,
        max_evaluations=max_evaluations,
        progress=False,
    )
    bar = tqdm(total=len(seeds), desc="demonstrations", disable=not progress)
    parts = list(
        map_ordered(
            job,
            chunks,
            workers=workers,
            ray_address=ray_address,
            on_result=lambda index, _: bar.update(len(chunks[index])),
        )
    )
    bar.close()
    data = {key: np.concatenate([p[key] for p in parts]) for key in _ALL_KEYS}
    _save(data, out)
    return data


def load_demonstrations(paths: str | Path | Sequence[str | Path]) -> dict[str, np.ndarray]:
    """Read and concatenate demonstration files written by :func:`collect_demonstrations`.

    Raises:
        ConfigError: a missing file, a file without the expected arrays, or mismatched shapes.
    """
    if isinstance(paths, str | Path):
        paths = [paths]
    parts: dict[str, list[np.ndarray]] = {key: [] for key in _ALL_KEYS}
    for path in paths:
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"demonstrations: no file {path}")
        try:
            with np.load(path) as data:
                missing = [key for key in _KEYS if key not in data]
                if missing:
                    raise ConfigError(f"demonstrations: {path} lacks {missing}")
                for key in _KEYS:
                    parts[key].append(np.asarray(data[key]))
                names = data["names"] if "names" in data else [f"random-{s}" for s in data["seeds"]]
                parts["names"].append(np.asarray(names, dtype=str))
        except ConfigError:
            raise
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
            raise ConfigError(
                f"demonstrations: {path} is damaged or not a .npz file ({clip(error)})"
            ) from None
    if not parts["seeds"]:
        raise ConfigError("demonstrations: no file given")
    try:
        merged = {key: np.concatenate(values) for key, values in parts.items()}
    except ValueError as error:
        raise ConfigError(f"demonstrations: files of different shapes ({error})") from None
    if len({merged[key].shape[0] for key in merged}) != 1:
        raise ConfigError("demonstrations: arrays of different lengths")
    return merged


def mirror_demonstrations(demonstrations: dict[str, np.ndarray], layout) -> dict[str, np.ndarray]:
    """The demonstrations plus their mirror images in the x-z plane (twice as many).

    Mirrors observations with :meth:`ObservationLayout.mirror_y` and negates the y entries of
    the actions (the problem is symmetric under ``y -> -y``; see that method).
    """
    actions = np.array(demonstrations["actions"], dtype=np.float32, copy=True)
    actions[:, 1::3] *= -1.0
    mirrored = {
        "observations": layout.mirror_y(demonstrations["observations"]),
        "actions": actions,
    }
    return {
        key: np.concatenate([demonstrations[key], mirrored.get(key, demonstrations[key])])
        for key in demonstrations
    }


def pretrain_policy(
    model,
    demonstrations: dict[str, np.ndarray],
    *,
    normalizer=None,
    epochs: int = 300,
    batch_size: int = 64,
    learning_rate: float = 1e-3,
    weight_decay: float = 0.0,
    seed: int = 0,
    progress: bool = False,
) -> list[float]:
    """Fit an SB3 policy's deterministic action to the demonstrations (behaviour cloning).

    The network trained is the one SB3 acts with: SAC's actor (``tanh`` of its mean) or PPO's
    action mean, by mean squared error on the target actions with Adam. When ``normalizer`` (a
    ``VecNormalize``) is given, its observation statistics are first updated with the
    demonstrations' observations, and the network sees normalized observations, as in
    training.

    Args:
        model: an SB3 ``SAC`` or ``PPO`` model.
        demonstrations: arrays of :func:`collect_demonstrations`.
        normalizer: the run's ``VecNormalize`` or None.
        epochs: passes over the demonstrations (>= 1).
        batch_size: minibatch size (>= 1).
        learning_rate: Adam step size (> 0).
        weight_decay: Adam's L2 penalty on the weights (>= 0); 1e-4 generalizes far better
            to held-out scenes than none (docs/results_rl.md).
        seed: seed of the minibatch order.
        progress: show a tqdm bar over epochs.

    Returns:
        The mean training loss of every epoch.

    Raises:
        InvalidArgumentError: bad schedule, an algorithm other than SAC/PPO, or demonstrations
            whose shapes do not match the model's spaces.
    """
    from dcm_gym.training.policy import require_train_extra

    require_train_extra("dcm_gym.training.imitation.pretrain_policy")
    import torch
    from tqdm.auto import tqdm

    if int(epochs) < 1 or int(batch_size) < 1 or not learning_rate > 0.0:
        raise InvalidArgumentError(
            f"epochs, batch_size, learning_rate: must be >= 1, >= 1, > 0, got {epochs}, "
            f"{batch_size}, {learning_rate}"
        )
    if not weight_decay >= 0.0:
        raise InvalidArgumentError(f"weight_decay: must be >= 0, got {weight_decay}")
    observations = np.asarray(demonstrations["observations"], dtype=np.float32)
    actions = np.asarray(demonstrations["actions"], dtype=np.float32)
    if observations.shape[1:] != model.observation_space.shape:
        raise InvalidArgumentError(
            f"demonstrations: observations of shape {observations.shape[1:]}, the model expects "
            f"{model.observation_space.shape} (other env settings?)"
        )
    if actions.shape[1:] != model.action_space.shape or actions.shape[0] != len(observations):
        raise InvalidArgumentError(
            f"demonstrations: actions of shape {actions.shape}, the model expects "
            f"(k, {model.action_space.shape[0]})"
        )
    if normalizer is not None and getattr(normalizer, "norm_obs", False):
        normalizer.obs_rms.update(observations)
        observations = normalizer.normalize_obs(observations).astype(np.float32)
    name = type(model).__name__
    if name == "SAC":
        network = model.actor

        def predict(obs):
            return network(obs, deterministic=True)

    elif name == "PPO":
        network = model.policy

        def predict(obs):
            return network.get_distribution(obs).distribution.mean

    else:
        raise InvalidArgumentError(f"model: expected an SB3 SAC or PPO model, got {name}")
    device = model.device
    obs_t = torch.as_tensor(observations, device=device)
    act_t = torch.as_tensor(actions, device=device)
    optimizer = torch.optim.Adam(
        network.parameters(), lr=float(learning_rate), weight_decay=float(weight_decay)
    )
    generator = torch.Generator().manual_seed(int(seed))
    network.train(True)
    losses: list[float] = []
    for _ in tqdm(range(int(epochs)), desc="pretrain", disable=not progress):
        order = torch.randperm(len(obs_t), generator=generator)
        total = 0.0
        for start in range(0, len(order), int(batch_size)):
            rows = order[start : start + int(batch_size)]
            loss = torch.mean((predict(obs_t[rows]) - act_t[rows]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * len(rows)
        losses.append(total / len(order))
    network.train(False)
    return losses
