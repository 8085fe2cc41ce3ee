"""Load a trained VRP placement policy and use it as a (fast) optimizer of g(V) (38).

A policy folder is a training run folder (see :mod:`dcm_gym.training.train`) or the shipped
copy under ``dcm_gym/policies``: ``model.zip``, optional ``vecnormalize.pkl`` and
``config.yml``. The shipped one is loaded with :func:`load_shipped_policy`.
"""

from __future__ import annotations

import pickle
import shutil
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dcm_gym._atomic import atomic_path, write_text
from dcm_gym._validation import short
from dcm_gym._yaml import load_file
from dcm_gym.errors import ConfigError, InvalidArgumentError, MissingDependencyError

__all__ = [
    "require_train_extra",
    "export_policy",
    "PlacementResult",
    "TrainedPolicy",
    "load_policy",
    "load_shipped_policy",
    "shipped_policy_path",
    "SHIPPED_POLICY",
]

#: Folder name of the shipped policy inside ``dcm_gym/policies``.
SHIPPED_POLICY = "vrp_placement"

_TRAIN_EXTRA = 'pip install "dcm_gym[train]"'


def require_train_extra(feature: str) -> tuple[Any, Any]:
    """Import torch and stable-baselines3, the ``train`` extra, for ``feature``.

    Args:
        feature: what needs them, named in the error (for example ``"load_shipped_policy"``).

    Returns:
        The ``torch`` and ``stable_baselines3`` modules.

    Raises:
        MissingDependencyError: either is not installed; the message names the extra.
    """
    try:
        import stable_baselines3
        import torch
    except ImportError as exc:
        raise MissingDependencyError(
            f"{feature} needs PyTorch and stable-baselines3, the 'train' extra of dcm_gym, "
            f"which is not installed ({exc}); install it with: {_TRAIN_EXTRA}"
        ) from None
    return torch, stable_baselines3


@dataclass(frozen=True)
class PlacementResult:
    """Waypoints placed by a policy episode.

    Attributes:
        V: (n, 3) waypoints with the lowest g seen during the episode (start included), m.
        cost: g(V).
        initial_cost: g at the rest VRPs.
        final_V: (n, 3) waypoints after the last step.
        final_cost: g(final_V).
        steps: policy steps taken.
        evaluations: g(V) evaluations the placement made (one per step in multi-step
            episodes; for one-step proposals 0 when certified, else 1; the start's is cached).
        seconds: wall time of the placement, s.
        history: g after each step.
        certified: the one-step proposal was certified (g = 0 exactly) without evaluating g.
        step: for one-step proposals, the fraction of the proposed displacement kept: the
            returned V is ``V_ini + step * (proposal - V_ini)`` (1: the proposal itself; see
            ``nearest`` in :meth:`TrainedPolicy.place`).
    """

    V: np.ndarray
    cost: float
    initial_cost: float
    final_V: np.ndarray
    final_cost: float
    steps: int
    evaluations: int
    seconds: float
    history: list[float] = field(default_factory=list)
    certified: bool = False
    step: float = 1.0


#: Resolution of the line search of :meth:`TrainedPolicy.place` (``nearest``): the kept step
#: is certified and the step ``2**-12`` of the proposal's displacement below it is not.
NEAREST_HALVINGS = 12


class TrainedPolicy:
    """An SB3 model with its observation normalization and environment settings.

    Args:
        model: a loaded SB3 algorithm (``PPO`` / ``SAC``).
        normalizer: the unpickled ``VecNormalize`` (observation statistics), or None.
        record: the run's ``config.yml`` contents.
        path: the folder it was loaded from.
    """

    def __init__(self, model, normalizer, record: dict[str, Any], path: Path) -> None:
        self.model = model
        self.normalizer = normalizer
        self.record = record
        self.path = path
        env_kwargs = dict(record.get("env_kwargs") or {})
        self.max_episode_steps = int(env_kwargs.pop("max_episode_steps", 20))
        env_kwargs.pop("scenario", None)
        env_kwargs.pop("n_scenarios", None)
        env_kwargs.pop("split_seed", None)
        env_kwargs.pop("render_mode", None)
        self.generator_kwargs = dict(env_kwargs.pop("generator_kwargs", None) or {})
        self.env_kwargs = env_kwargs

    def __repr__(self) -> str:
        return (
            f"TrainedPolicy({self.record.get('algo', '?')}, {self.record.get('timesteps', '?')} "
            f"steps, seed {self.record.get('seed', '?')}, from {self.path})"
        )

    def act(self, observation: np.ndarray) -> np.ndarray:
        """Deterministic action of the policy for one raw (unnormalized) observation.

        The same numbers as ``model.predict(observation, deterministic=True)``: the policy's
        own ``_predict`` under ``no_grad``, then the clip (or unsquashing) to the action
        space that ``predict`` applies. What ``predict`` adds per call is left out: it puts
        the networks in eval mode (done once here) and checks the observation's layout (a
        single observation of the env this policy was trained on). For an actor-critic
        policy with a diagonal Gaussian (PPO, the shipped kind) the deterministic action is
        the Gaussian's mean, ``action_net`` of the actor's latent: that forward pass is run
        directly, the same modules on the same tensor, without building the distribution
        object ``_predict`` takes its mode from (half the time of a call).
        """
        torch, _ = require_train_extra("TrainedPolicy.act")
        if self.normalizer is not None:
            observation = self.normalizer.normalize_obs(observation)
        policy = self.model.policy
        if policy.training:
            policy.set_training_mode(False)
        space = policy.observation_space
        tensor = torch.as_tensor(np.asarray(observation).reshape((-1, *space.shape)))
        with torch.no_grad():
            tensor = tensor.to(policy.device)
            if _gaussian_actor_critic(policy):
                features = policy.extract_features(tensor, policy.pi_features_extractor)
                action = policy.action_net(policy.mlp_extractor.forward_actor(features))
            else:
                action = policy._predict(tensor, deterministic=True)
        action = action.cpu().numpy().reshape(policy.action_space.shape)
        if policy.squash_output:
            action = policy.unscale_action(action)
        else:
            action = np.clip(action, policy.action_space.low, policy.action_space.high)
        return np.asarray(action, dtype=np.float32)

    def make_env(self, scenario: object = "toro_hemisphere"):
        """A bare :class:`VrpPlacementEnv` with the settings the policy was trained with."""
        from dcm_gym.envs.vrp_placement import VrpPlacementEnv

        return VrpPlacementEnv(scenario=scenario, **self.env_kwargs)

    def place(
        self,
        scenario,
        *,
        steps: int | None = None,
        env=None,
        check: bool = True,
        nearest: bool = True,
    ) -> PlacementResult:
        """Run one deterministic episode on ``scenario`` and return the best waypoints seen.

        One-step policies (``max_episode_steps: 1``, the shipped kind) propose every waypoint
        at once and never evaluate g(V) to do it. With ``check`` the proposal then goes through
        the exact certificate of :mod:`dcm_gym.planning.certificate` (every hull point
        feasible, i.e. g = 0, without testing the points one by one); only a proposal it
        rejects costs one g(V) evaluation, to return the better of it and ``V_ini``. Without
        ``check`` the proposal is returned as it is. Longer episodes step the environment,
        one g(V) per step, and return the best waypoints of the episode.

        With ``nearest`` (and ``check``), a certified proposal is pulled back towards the rest
        VRPs: on the segment ``V_ini + s (proposal - V_ini)``, ``s`` in [0, 1], a bisection of
        :data:`NEAREST_HALVINGS` steps keeps the smallest ``s`` it finds whose waypoints the
        certificate proves to have g = 0 (``s = 0`` when V_ini has g = 0 already). The
        returned V still has g = 0, proven; it only moves the VRPs as far from V_ini as the
        policy's direction needs. The shipped policy imitates margin-optimal placements, which
        lean the CoM far towards hand supports; the full step often makes the torso press on
        the rail or wall under the hand, the nearest certified one walks (README, "executable
        plans"). ``nearest=False`` returns the full proposal.

        ``seconds`` and ``evaluations`` cover the placement only; the g(V) of the returned
        waypoints is computed afterwards for the record when the placement did not need it.

        Args:
            scenario: a Scenario or a scenario name.
            steps: episode length; default the ``max_episode_steps`` trained with.
            env: an environment from :meth:`make_env` to reuse (faster for many scenarios).
            check: certify one-step proposals (see above).
            nearest: pull certified one-step proposals back towards V_ini (see above).

        Returns:
            The :class:`PlacementResult`.
        """
        count = self.max_episode_steps if steps is None else int(steps)
        if count < 0:
            raise InvalidArgumentError(f"steps: must be >= 0, got {steps}")
        env = self.make_env(scenario) if env is None else env
        if count == 1:
            return self._propose(env, scenario, check, nearest)
        start = time.perf_counter()
        observation, info = env.reset(options={"scenario": scenario})
        best_V, best_cost = info["V"], info["g"]
        initial_cost = info["g"]
        history: list[float] = []
        taken = 0
        for _ in range(count):
            observation, _, terminated, _, info = env.step(self.act(observation))
            taken += 1
            history.append(info["g"])
            if info["g"] < best_cost:
                best_V, best_cost = info["V"], info["g"]
            if terminated:
                break
        seconds = time.perf_counter() - start
        return PlacementResult(
            V=best_V,
            cost=float(best_cost),
            initial_cost=float(initial_cost),
            final_V=info["V"],
            final_cost=float(info["g"]),
            steps=taken,
            evaluations=taken,
            seconds=seconds,
            history=history,
        )

    def _propose(self, env, scenario, check: bool, nearest: bool) -> PlacementResult:
        from dcm_gym.envs.sources import prepare_scenario  # names and paths too

        return self.propose(prepare_scenario(scenario), check=check, nearest=nearest, env=env)

    def propose(self, scene, *, check: bool = True, nearest: bool = True, env=None):
        """One-step placement of a prepared scene: observe, act, certify (no env reset).

        The observation is :func:`dcm_gym.envs.build_observation` of the rest VRPs, the
        action moves them by at most ``max_step`` inside ``V_ini +- region_half_extents``
        (as one env step would), and the proposal goes through the exact certificate; see
        :meth:`place` for ``check`` and ``nearest``.

        Args:
            scene: a :class:`dcm_gym.planning.scene.PreparedScenario`.
            check: certify the proposal.
            nearest: pull a certified proposal back towards V_ini.
            env: an env of :meth:`make_env` whose settings to use; default one made once.

        Returns:
            The :class:`PlacementResult`.
        """
        from dcm_gym.envs import build_observation
        from dcm_gym.planning.certificate import certificate_for

        base = (self._settings_env() if env is None else env).unwrapped
        start = time.perf_counter()
        initial_cost = float(scene.start_cost)
        rest = scene.rest
        model = scene.cost_model
        observation = build_observation(scene, rest, base.layout, base.region_half_extents)
        action = np.clip(self.act(observation).reshape(base.max_waypoints, 3), -1.0, 1.0)
        proposal = np.clip(
            rest + action[: rest.shape[0]] * base.max_step,
            rest - base.region_half_extents,
            rest + base.region_half_extents,
        )
        V, evaluations, step = proposal, 0, 1.0
        certificate = certificate_for(model) if check else None
        certified = False
        if check:
            # with ``nearest`` the groups proven at V_ini are certified at the proposal by the
            # line search's last evaluation (one call for both), not here
            proposal_margin = _proposal_margin(certificate, rest, proposal, others=not nearest)
            certified = proposal_margin <= 0.0
            if certified and nearest:
                found = _nearest_certified_step(certificate, rest, proposal, proposal_margin)
                certified = found is not None
                if certified:
                    step = found
                    V = rest + step * (proposal - rest)
        if certified:
            proposal_cost = 0.0
        elif check:  # rejected: one g(V) decides between the proposal and V_ini
            proposal_cost = model.cost(proposal)
            evaluations = 1
            if proposal_cost >= initial_cost:
                V = rest
        seconds = time.perf_counter() - start
        if not check:  # g of the unchecked proposal, for the record only
            proposal_cost = model.cost(proposal)
        cost = min(proposal_cost, initial_cost) if check else proposal_cost
        return PlacementResult(
            V=np.array(V, dtype=float),
            cost=float(cost),
            initial_cost=initial_cost,
            final_V=proposal,
            final_cost=float(proposal_cost),
            steps=1,
            evaluations=evaluations,
            seconds=seconds,
            history=[float(proposal_cost)],
            certified=certified,
            step=float(step) if V is not rest else 0.0,
        )

    def _settings_env(self):
        """An env with the policy's settings, made once: its action and observation layout."""
        env = self.__dict__.get("_env")
        if env is None:
            env = self._env = self.make_env()
        return env


def _gaussian_actor_critic(policy) -> bool:
    """True for an SB3 actor-critic policy whose deterministic action is ``action_net``'s output.

    That is a diagonal Gaussian (its mode is its mean) with no squashing.
    """
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    return (
        isinstance(policy, ActorCriticPolicy)
        and type(policy.action_dist) is DiagGaussianDistribution
        and not policy.squash_output
    )


def _split(certificate, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rest VRPs' margins, the stance groups' waypoints unproven there, and the others.

    Computed once per certificate and rest VRPs (a scene's are fixed).

    Whole stance groups on each side (:meth:`FeasibilityCertificate.stance_closure`), so the
    two sides' margins together are the certificate's margins, each computed once.
    """
    known = certificate.__dict__.setdefault("_split_at", {})
    key = rest.tobytes()
    if key not in known:
        rest_margins = certificate.waypoint_margins(rest)
        failing = np.flatnonzero(rest_margins > 0.0)
        unproven = certificate.stance_closure(failing) if failing.size else failing
        others = np.setdiff1d(np.arange(certificate.n), unproven)
        known[key] = (rest_margins, unproven, others)
    return known[key]


def _proposal_margin(
    certificate, rest: np.ndarray, proposal: np.ndarray, others: bool = True
) -> float:
    """The worst certificate margin at the proposal, or a positive lower bound of it.

    The waypoints unproven at the rest VRPs are checked first: a positive margin there
    rejects the proposal without the others (the value is then a lower bound, > 0). With
    ``others=False`` only they are checked: the value is the worst margin of their groups,
    and the caller certifies the other groups (:func:`_nearest_certified_step` does).
    """
    _, unproven, proven = _split(certificate, rest)
    worst = -np.inf
    for part in (unproven, proven) if others else (unproven,):
        if part.size:
            worst = max(worst, float(np.max(certificate.stance_margins_many(proposal[None], part))))
            if worst > 0.0:
                break
    return worst


def _nearest_certified_step(
    certificate, rest: np.ndarray, proposal: np.ndarray, proposal_margin: float
) -> float | None:
    """A certified s in [0, 1] with ``rest + (s - 2**-NEAREST_HALVINGS) (proposal - rest)`` not.

    ``proposal_margin`` (<= 0) is the proposal's worst margin over the stance groups with a
    waypoint not certified at the rest VRPs (:func:`_proposal_margin` with
    ``others=False``); the other groups are certified at the proposal here. ``None`` when
    they fail there: the proposal is not certified, and no step is returned.

    On the segment ``V(s) = rest + s (proposal - rest)`` the worst certificate margin
    ``phi(s) = max_i m_i(V(s))`` is > 0 where V(s) is not certified and <= 0 where it is.
    ``s = 0`` is tried first (the rest VRPs certified: every group is proven there, and the
    proposal is certified on them all in one evaluation). Then a bracket ``[low, high]``
    with ``phi(low) > 0 >= phi(high)`` shrinks until it is ``2**-NEAREST_HALVINGS`` wide
    (:func:`_regula_falsi`).

    The search evaluates only the unproven groups
    (:meth:`FeasibilityCertificate.stance_margins_many`): a positive margin there proves a
    step uncertified, so ``low`` stays uncertified exactly. The other groups pass at
    ``s = 0``; they are evaluated once, at ``high`` and at the proposal together (one call
    of two waypoint sets). If they fail at the proposal, ``None``; if they fail only at
    ``high`` (a group proven at both ends that fails in between), the search runs again on
    every waypoint. ``high`` is always a step whose waypoints the certificate proved
    (g = 0 exactly), and it is returned.
    """
    rest_margins, unproven, others = _split(certificate, rest)
    direction = proposal - rest
    if unproven.size == 0:  # V_ini certified: it is the nearest step if the proposal is
        at_proposal = float(np.max(certificate.stance_margins_many(proposal[None], others)))
        return 0.0 if at_proposal <= 0.0 else None

    def worst(step: float, part: np.ndarray) -> float:
        V = (rest + step * direction)[None]
        return float(np.max(certificate.stance_margins_many(V, part)))

    f_low, f_high = float(np.max(rest_margins)), float(proposal_margin)
    high = _regula_falsi(lambda step: worst(step, unproven), f_low, f_high)
    if others.size == 0:
        return high
    ends = np.stack([rest + high * direction, proposal])
    at_high, at_proposal = np.max(certificate.stance_margins_many(ends, others), axis=1)
    if at_proposal > 0.0:
        return None
    if at_high <= 0.0:
        return high
    every = np.arange(certificate.n)  # a group proven at both ends fails in between
    f_high = max(f_high, float(at_proposal))
    return _regula_falsi(lambda step: worst(step, every), f_low, f_high)


def _regula_falsi(worst, f_low: float, f_high: float) -> float:
    """Shrink ``[0, 1]`` with ``worst(0) = f_low > 0 >= worst(1) = f_high`` to the tolerance.

    Each step evaluates one point strictly inside the bracket ``[low, high]`` and keeps the
    half whose ends have opposite signs, so ``worst(low) > 0 >= worst(high)`` always holds
    and ``high`` is returned once ``high - low <= 2**-NEAREST_HALVINGS``. The point is:

    - the root of the parabola through the bracket ends and the last point evaluated
      (inverse quadratic interpolation, as in Brent's method) when it lies inside, else
      the secant of the bracket ends with the Illinois halving of a kept end's value;
    - moved half a tolerance past that estimate, away from the bracket end it is near,
      when it lies within one tolerance of that end: evaluated there, a point on the far
      side of the root closes the bracket in one step;
    - the bracket's middle whenever two steps in a row did not halve it.
    """
    tolerance = 2.0**-NEAREST_HALVINGS
    low, high = 0.0, 1.0
    last = None  # the last point evaluated, (s, value), when it is not a bracket end's value
    side = 0  # which end the last two steps kept (Illinois: halve the other end's value)
    widths = [high - low]
    while high - low > tolerance:
        width = high - low
        if len(widths) >= 3 and widths[-1] > 0.5 * widths[-3]:
            middle = 0.5 * (low + high)  # the estimates stall: bisect
        else:
            middle = high - f_high * width / (f_high - f_low)
            if last is not None:
                quadratic = _inverse_quadratic(low, f_low, high, f_high, *last)
                if low < quadratic < high:
                    middle = quadratic
            if middle - low < tolerance:
                middle = min(middle + 0.5 * tolerance, low + 0.999 * tolerance)
            elif high - middle < tolerance:
                middle = max(middle - 0.5 * tolerance, high - 0.999 * tolerance)
        nudge = min(0.25 * tolerance, 0.25 * width)
        middle = min(max(middle, low + nudge), high - nudge)
        f_middle = worst(middle)
        if f_middle <= 0.0:
            last = (high, f_high)
            high, f_high = middle, f_middle
            if side == 1:
                f_low *= 0.5
                last = None
            side = 1
        else:
            last = (low, f_low)
            low, f_low = middle, f_middle
            if side == -1:
                f_high *= 0.5
                last = None
            side = -1
        widths.append(high - low)
    return high


def _inverse_quadratic(a: float, fa: float, b: float, fb: float, c: float, fc: float) -> float:
    """The s where the parabola s(f) through three points (s, f) has f = 0 (NaN if two f tie)."""
    if fa == fb or fa == fc or fb == fc:
        return float("nan")
    return (
        a * fb * fc / ((fa - fb) * (fa - fc))
        + b * fa * fc / ((fb - fa) * (fb - fc))
        + c * fa * fb / ((fc - fa) * (fc - fb))
    )


def load_policy(
    path: str | Path, device: str = "cpu", torch_threads: int | None = 1
) -> TrainedPolicy:
    """Load a policy folder (or its ``model.zip``).

    ``torch_threads`` sets ``torch.set_num_threads`` (default 1, fastest for the small MLP
    on a single observation); None leaves it unchanged.

    Raises:
        ConfigError: the folder lacks ``model.zip`` or ``config.yml``, names an unknown algo,
            or holds a damaged ``model.zip``, ``config.yml`` or ``vecnormalize.pkl`` (the
            message names the file).
        MissingDependencyError: the ``train`` extra (torch, stable-baselines3) is missing.
    """
    torch, _ = require_train_extra("load_policy")
    from stable_baselines3 import PPO, SAC

    if torch_threads is not None:
        torch.set_num_threads(int(torch_threads))
    folder = Path(path)
    if folder.suffix == ".zip":
        folder = folder.parent
    model_path = folder / "model.zip"
    config_path = folder / "config.yml"
    if not model_path.is_file():
        raise ConfigError(f"{folder}: no model.zip (expected a training run or policy folder)")
    if not config_path.is_file():
        raise ConfigError(f"{folder}: no config.yml next to model.zip")
    record = load_file(config_path, ConfigError, what="policy config.yml") or {}
    if not isinstance(record, dict):
        raise ConfigError(f"{config_path}: expected a mapping, got {type(record).__name__}")
    algo = str(record.get("algo", "")).lower()
    algorithms = {"ppo": PPO, "sac": SAC}
    if algo not in algorithms:
        raise ConfigError(f"{config_path}: algo: expected 'ppo' or 'sac', got {short(algo)}")
    try:
        model = algorithms[algo].load(model_path, device=device)
    except Exception as exc:  # noqa: BLE001 - SB3 raises many kinds for a damaged archive
        raise ConfigError(
            f"{model_path}: cannot be loaded as a {algo.upper()} model (damaged or not a "
            f"stable-baselines3 archive: {type(exc).__name__}: {short(str(exc), 200)})"
        ) from None
    normalizer = None
    stats = folder / "vecnormalize.pkl"
    if stats.is_file():
        try:
            with stats.open("rb") as handle:
                normalizer = pickle.load(handle)  # noqa: S301 - our own training output
            normalizer.training = False
        except Exception as exc:  # noqa: BLE001 - unpickling fails in many ways
            raise ConfigError(
                f"{stats}: cannot be loaded as VecNormalize statistics (damaged: "
                f"{type(exc).__name__}: {short(str(exc), 200)})"
            ) from None
    return TrainedPolicy(model, normalizer, record, folder)


def shipped_policy_path() -> Path:
    """Folder of the policy shipped inside the package."""
    return Path(str(resources.files("dcm_gym.policies") / SHIPPED_POLICY))


def load_shipped_policy(device: str = "cpu") -> TrainedPolicy:
    """Load the small policy shipped with dcm_gym (see ``dcm_gym/policies/README.md``).

    It was trained on ``dcm_gym/VrpPlacementOneStep-v0`` (one-step episodes, ``max_step``
    0.3 m, gamma 0); :meth:`TrainedPolicy.make_env` builds an env with those settings.

    Raises:
        MissingDependencyError: the ``train`` extra (torch, stable-baselines3) is missing;
            the message says ``pip install "dcm_gym[train]"``.
    """
    require_train_extra("load_shipped_policy")
    return load_policy(shipped_policy_path(), device=device)


def export_policy(run_dir: str | Path, dest: str | Path, checkpoint: str | int = "best") -> Path:
    """Copy a training run's policy into a self-contained folder (as shipped in the package).

    Args:
        run_dir: a :func:`dcm_gym.training.train` run folder.
        dest: the policy folder to write (created; existing files are replaced).
        checkpoint: ``"final"`` (``model.zip``), ``"best"`` (the checkpoint at the
            EvalCallback evaluation with the best mean reward; needs ``checkpoint_freq`` to
            divide ``eval_freq``), or a step count of a saved checkpoint.

    Returns:
        ``dest``, holding ``model.zip``, ``vecnormalize.pkl`` (if any), ``config.yml`` (the
        run's record plus ``selected_checkpoint`` and ``selection``), ``monitor/`` and
        ``evaluations.npz``.

    Raises:
        ConfigError: missing run files, or no checkpoint at the selected step.
    """
    run = Path(run_dir)
    out = Path(dest)
    record_path = run / "config.yml"
    if not record_path.is_file():
        raise ConfigError(f"{run}: no config.yml (not a finished training run)")
    record = yaml.safe_load(record_path.read_text()) or {}
    evaluations = run / "eval" / "evaluations.npz"
    selection = "final model of the run"
    if checkpoint == "final":
        model, stats = run / "model.zip", run / "vecnormalize.pkl"
    else:
        if checkpoint == "best":
            if not evaluations.is_file():
                raise ConfigError(f"{run}: no eval/evaluations.npz to pick the best checkpoint")
            data = np.load(evaluations)
            means = data["results"].mean(axis=1)
            best = int(np.argmax(means))  # first best, as EvalCallback keeps it
            step = int(data["timesteps"][best])
            listing = ", ".join(
                f"{int(t)}: {-float(m):.3f}" for t, m in zip(data["timesteps"], means, strict=True)
            )
            selection = (
                "EvalCallback best mean reward (deterministic) on the eval env "
                f"{record.get('experiment', {}).get('eval_env_kwargs')}; mean g by step: "
                f"{listing}"
            )
        else:
            step = int(checkpoint)
            selection = f"checkpoint at {step} steps (chosen by the user)"
        model = run / "checkpoints" / f"model_{step}_steps.zip"
        stats = run / "checkpoints" / f"model_vecnormalize_{step}_steps.pkl"
        record["selected_checkpoint"] = step
    if not model.is_file():
        raise ConfigError(f"{run}: no model at {model.name} (checkpoint_freq must divide it)")
    out.mkdir(parents=True, exist_ok=True)
    _copy_atomic(model, out / "model.zip")  # each file complete or absent, never partial
    if stats.is_file():
        _copy_atomic(stats, out / "vecnormalize.pkl")
    elif (out / "vecnormalize.pkl").exists():
        (out / "vecnormalize.pkl").unlink()
    record["selection"] = selection
    record["run_folder"] = str(run)
    if (run / "monitor").is_dir():
        for source in sorted((run / "monitor").rglob("*")):
            if source.is_file():
                _copy_atomic(source, out / "monitor" / source.relative_to(run / "monitor"))
    if evaluations.is_file():
        _copy_atomic(evaluations, out / "evaluations.npz")
    # config.yml last: a folder without it is not a policy (load_policy refuses it)
    write_text(out / "config.yml", yaml.safe_dump(record, sort_keys=False))
    return out


def _copy_atomic(source: Path, target: Path) -> None:
    """Copy a file through a temporary file beside ``target`` and a rename."""
    with atomic_path(target) as temporary:
        shutil.copyfile(source, temporary)
