"""``dcm_gym/VrpPlacement-v0``: place the VRP waypoints of a multi-contact motion (Section V)."""

from __future__ import annotations

import weakref
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from dcm_gym._validation import as_float_array, short
from dcm_gym.envs.observation import ObservationLayout, stance_geometry
from dcm_gym.envs.sources import PreparedScenario, make_source, prepared, rekeyed
from dcm_gym.envs.threads import limit_worker_threads
from dcm_gym.errors import DcmGymError, InvalidArgumentError, OutOfRangeError, ShapeError

__all__ = ["VrpPlacementEnv"]

#: Prepared scenes whose padded geometry and observation template an env keeps (the default
#: pool of 1,000 and more).
_VIEWS_KEPT = 2048


class VrpPlacementEnv(gym.Env):
    r"""Place the VRP waypoints of a multi-contact motion so that its CoM hulls are feasible.

    ## Description

    A humanoid moves through a sequence of stances (sets of foot and hand contacts). Its motion is
    generated from ``n`` VRP (virtual repellent point) waypoints ``V = [v_1 ... v_n]`` by the DCM
    piecewise interpolation of Mesesan et al. (RA-L 2018), with ``x_s = v_1`` (CoM start) and
    ``xi_f = v_n`` (final DCM). The phase durations are unknown, so each CoM waypoint ``x_i``
    can lie anywhere in its bounded convex hull ``H_{x_i}`` (Algorithm 1). The agent moves the
    waypoints to maximise the share of hull points ``q`` for which the stance of waypoint ``i`` is
    kinematically reachable and can supply the CoM wrench ``[m (q - v_i) / b^2 - m g; 0]``
    (contact-wrench QP (34)), i.e. to minimise the cost ``g(V)`` of eq. (38):

    ``g(V) = sum_i (1 - #F_i(V) / #Q_i(V))``, in ``[0, n]``.

    This is the paper's black-box problem (39), solved there with Nelder-Mead, posed as an
    episodic control task: each step adjusts all waypoints a little.

    ## Action Space

    A ``Box(-1, 1, (3 * max_waypoints,), float32)``: for waypoint slot ``i`` the entries
    ``3i .. 3i + 2`` are a displacement in the world frame, scaled by ``max_step`` (m per step and
    axis). Entries of padded slots (``i >= n``) are ignored. Actions outside [-1, 1] are clipped;
    an action of the wrong shape or with NaN/inf raises ``ShapeError`` / ``NonFiniteError``.
    After the step each waypoint is clipped into the box ``r_i +- region_half_extents`` around
    the rest VRP ``r_i`` (36) of its stance.

    | Num             | Action                                   | Min | Max |
    |-----------------|------------------------------------------|-----|-----|
    | 3i, 3i+1, 3i+2  | x, y, z step of waypoint i / `max_step`  | -1  | 1   |

    ## Observation Space

    A float32 ``Box`` of fixed length ``2 + max_waypoints * (5 + 9 * max_contacts)`` with finite
    bounds (every entry is clipped into them). Waypoints and contacts are padded with masks so
    that every scenario of a family has the same shape; positions are relative to the waypoints.

    | Entries                  | Observation                                  | Min | Max |
    |--------------------------|----------------------------------------------|-----|-----|
    | 0                        | g(V) / max_waypoints                         | 0   | 1   |
    | 1                        | n / max_waypoints                            | 0   | 1   |
    | waypoint slot i: 0       | waypoint mask                                | 0   | 1   |
    | waypoint slot i: 1-3     | (v_i - r_i) / region_half_extents            | -1  | 1   |
    | waypoint slot i: 4       | feasible fraction #F_i / #Q_i of (38)        | 0   | 1   |
    | contact slot j: 0-2      | contact mask, is_hand, is_surface            | 0   | 1   |
    | contact slot j: 3-5      | (p_j - v_i) / position_scale, world frame    | -B  | B   |
    | contact slot j: 6-8      | contact normal, world frame                  | -1  | 1   |

    Contact slots ``j`` describe the stance of waypoint ``i``; ``B = position_bound``. See
    :mod:`dcm_gym.envs.observation` for the exact layout.

    ## Rewards

    ``r = -g(V)`` after the step, a Python float in ``[-n, 0]``. ``info`` carries the parts:
    ``"g"`` (= -r), ``"g_start"`` (g at the rest VRPs), ``"feasible_fractions"`` (n,),
    ``"n_points"`` (n,) hull points per waypoint, ``"is_success"`` (``g <= success_threshold``),
    ``"scenario"`` (its name) and ``"V"`` (n, 3) the current waypoints in m.

    ## Starting State

    ``reset`` draws a scenario from the configured source with ``self.np_random`` and starts at
    ``V_ini``, the rest VRPs (36) repeated by the waypoint-to-stance map. Rest VRPs and the cost
    model are computed once per scenario and cached. ``reset(options={"scenario": s})`` forces a
    scenario (name, path or Scenario); ``options={"V": V}`` starts from given waypoints (n, 3)
    (clipped into the region).

    ## Episode End

    * Termination: ``g(V) <= success_threshold`` when ``terminate_on_success`` (default ``True``).
    * Truncation: ``max_episode_steps`` steps (20 when made with ``gymnasium.make``), applied by
      Gymnasium's ``TimeLimit`` wrapper.

    ## Arguments

    | Parameter              | Type             | Default           | Description       |
    |------------------------|------------------|-------------------|-------------------|
    | `scenario`             | str, Scenario,   | `"training"`      | name or YAML path, |
    |                        | list, source     |                   | Scenario, list, or |
    |                        |                  |                   | `"training"` /    |
    |                        |                  |                   | `"held_out"` split |
    | `n_scenarios`          | int or None      | `None` (1000)     | pool of a split   |
    | `split_seed`           | int              | `0`               | first split seed  |
    | `generator_kwargs`     | dict or None     | `None`            | of `generate`     |
    | `max_waypoints`        | int              | `12`              | waypoint slots    |
    | `max_contacts`         | int              | `4`               | contacts / stance |
    | `max_step`             | float or (3,)    | `0.03`            | m per step, axis  |
    | `region_half_extents`  | float or (3,)    | `0.3`             | m around r_i      |
    | `success_threshold`    | float            | `0.0`             | success: g <= it  |
    | `terminate_on_success` | bool             | `True`            | end on success    |
    | `position_scale`       | float            | `1.0`             | m, contact scale  |
    | `position_bound`       | float            | `5.0`             | clip of positions |
    | `render_mode`          | str or None      | `None`            | `"rgb_array"`     |
    | `redraw_feasible`      | int              | `4`               | redraws of solved |

    ``n_scenarios`` is the pool size of a generator split (pool index k is split seed
    ``split_seed + k``, see ``dcm_gym.scenarios.training_seeds`` / ``held_out_seeds``, drawn
    by ``dcm_gym.scenarios.generate(seed, **generator_kwargs)``);
    ``max_step`` is the largest waypoint displacement per step and axis; every waypoint stays in
    the box ``r_i +- region_half_extents`` around its stance's rest VRP.
    ``redraw_feasible``: a drawn scene that already starts solved (``g(V_ini) <=
    success_threshold``) teaches nothing, so ``reset`` draws again, up to this many times
    (from a pool of more than one scene; the last draw is kept). This down-weights such scenes
    by ``p**(k+1)`` for a pool share ``p`` of solved starts; 0 keeps every draw.

    ``render_mode="rgb_array"`` returns (H, W, 3) frames of a top and a side view (matplotlib,
    off-screen); ``"rgb_array_list"`` through ``gymnasium.make`` collects them
    (``RenderCollection``). ``"human"`` is refused with an ``InvalidArgumentError``, also
    through ``gymnasium.make`` (which would otherwise wrap the env in its pygame
    ``HumanRendering``).

    The environment pickles (pickle and cloudpickle, before and after reset): the copy
    continues the episode exactly, with the same random state. The prepared scene is not in
    the pickle; the copy takes it from the process-wide cache or rebuilds it. Built in a
    :mod:`multiprocessing` worker (``SubprocVecEnv``, ``AsyncVectorEnv``), the environment
    limits BLAS to one thread per worker (:mod:`dcm_gym.envs.threads`).

    ```python
    >>> import gymnasium as gym, dcm_gym
    >>> env = gym.make("dcm_gym/VrpPlacement-v0", scenario="toro_hemisphere")
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    ```

    ## Version History

    * v0: Initial release (reward ``-g(V)``, padded relative observation, 20 steps).
      ``dcm_gym/VrpPlacementOneStep-v0`` is the same class with the shipped policy's
      settings: ``max_episode_steps=1``, ``max_step=0.3``, ``n_scenarios=150``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: object = "training",
        n_scenarios: int | None = None,
        split_seed: int = 0,
        generator_kwargs: dict[str, Any] | None = None,
        max_waypoints: int = 12,
        max_contacts: int = 4,
        max_step: float | Sequence[float] = 0.03,
        region_half_extents: float | Sequence[float] = 0.3,
        success_threshold: float = 0.0,
        terminate_on_success: bool = True,
        position_scale: float = 1.0,
        position_bound: float = 5.0,
        render_mode: str | None = None,
        redraw_feasible: int = 4,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            hint = (
                "; there is no window rendering: take the rgb_array frames of render() and "
                "show them yourself (for example with matplotlib's imshow)"
                if render_mode == "human"
                else ""
            )
            raise InvalidArgumentError(
                f"render_mode: expected one of {self.metadata['render_modes']} or None, "
                f"got {short(render_mode)}{hint}"
            )
        self.render_mode = render_mode
        limit_worker_threads()
        self.max_waypoints = _positive_int("max_waypoints", max_waypoints)
        self.max_contacts = _positive_int("max_contacts", max_contacts)
        self.max_step = _positive_vector("max_step", max_step)
        self.region_half_extents = _positive_vector("region_half_extents", region_half_extents)
        threshold = float(success_threshold)
        if not np.isfinite(threshold) or threshold < 0.0:
            raise OutOfRangeError(f"success_threshold: must be finite and >= 0, got {threshold}")
        self.success_threshold = threshold
        self.terminate_on_success = bool(terminate_on_success)
        if isinstance(redraw_feasible, bool) or not isinstance(redraw_feasible, int | np.integer):
            raise InvalidArgumentError(
                f"redraw_feasible: expected an integer >= 0, got {short(redraw_feasible)}"
            )
        if redraw_feasible < 0:
            raise OutOfRangeError(f"redraw_feasible: must be >= 0, got {redraw_feasible}")
        self.redraw_feasible = int(redraw_feasible)
        self.layout = ObservationLayout(
            max_waypoints=self.max_waypoints,
            max_contacts=self.max_contacts,
            position_scale=_positive_float("position_scale", position_scale),
            position_bound=_positive_float("position_bound", position_bound),
        )
        self.source = make_source(scenario, n_scenarios, int(split_seed), generator_kwargs)
        self.observation_space = self.layout.space()
        self.action_space = spaces.Box(
            low=-1.0, high=1.0, shape=(3 * self.max_waypoints,), dtype=np.float32
        )
        self._bounds = self.layout.bounds()
        self._current: PreparedScenario | None = None
        self._draw = None  # (key, builder) of the current scenario, what a pickle keeps
        self._geometry = self._template = None
        self._scene_views: OrderedDict[int, tuple] = OrderedDict()  # id(entry) -> views
        self._lower = self._upper = None
        self._V: np.ndarray | None = None
        self._cost = 0.0
        self._fractions: np.ndarray | None = None
        self._n_points: np.ndarray | None = None
        self._renderer = None

    # ------------------------------------------------------------------ Gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at the rest VRPs of a newly drawn scenario (see class docstring)."""
        super().reset(seed=seed)
        options = _checked_options(options)
        if options.get("scenario") is not None:
            try:
                key, build = make_source(options["scenario"]).draw(self.np_random)
                entry = prepared(key, build)
            except DcmGymError as exc:
                raise type(exc)(f"options['scenario']: {exc}") from None
        else:
            key, build = self.source.draw(self.np_random)
            entry = prepared(key, build)
            for _ in range(self.redraw_feasible if self.source.size > 1 else 0):
                if entry.start_cost > self.success_threshold:
                    break  # a scene with something to improve
                key, build = self.source.draw(self.np_random)
                entry = prepared(key, build)
        self._draw = (key, build)
        if entry is not self._current:
            self._use(entry)
        if options.get("V") is not None:
            V = as_float_array("options['V']", options["V"], entry.rest.shape)
            self._set_waypoints(np.clip(V, self._lower, self._upper))
        else:
            self._V = entry.rest.copy()
            self._cost = entry.start_cost
            self._fractions = entry.start_fractions.copy()
            self._n_points = entry.start_n_points.copy()
        return self._observation(), self._info()

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Move the waypoints by ``action * max_step``; reward ``-g(V)`` (see class docstring)."""
        if self._current is None:
            raise gym.error.ResetNeeded("VrpPlacementEnv.step: call reset() before step()")
        self._set_waypoints(self.waypoints_after(action))
        reward = -float(self._cost)
        success = self._cost <= self.success_threshold
        terminated = bool(success and self.terminate_on_success)
        return self._observation(), reward, terminated, False, self._info()

    def render(self) -> np.ndarray | None:
        """Draw stances, hull outlines and waypoints; an (H, W, 3) uint8 image for rgb_array."""
        if self.render_mode is None:
            gym.logger.warn("VrpPlacementEnv.render: render_mode is None, nothing is drawn")
            return None
        if self._current is None:
            raise gym.error.ResetNeeded("VrpPlacementEnv.render: call reset() before render()")
        if self._renderer is None:
            from dcm_gym.envs.render import PlacementRenderer

            self._renderer = PlacementRenderer()
        hull_points = getattr(self._current.cost_model, "hull_points", None)
        hulls = None if hull_points is None else hull_points(self._V)
        return self._renderer.draw(
            self._current.scenario, self._V, self._current.rest, self._fractions, self._cost, hulls
        )

    def close(self) -> None:
        """Release the figure used for rendering (safe to call more than once)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ pickling
    def __getstate__(self) -> dict[str, Any]:
        """State without the prepared scene (rebuilt from its cache key) and the figures."""
        state = dict(self.__dict__)
        state["_current"] = None
        state["_renderer"] = None
        state["_scene_views"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._scene_views = OrderedDict()
        limit_worker_threads()
        if self._draw is not None:
            key, build = self._draw
            self._draw = (rekeyed(key, build), build)
            self._use(prepared(*self._draw))

    # ------------------------------------------------------------------ accessors
    @property
    def scenario(self):
        """The current episode's :class:`dcm_gym.scenarios.Scenario` (None before reset)."""
        return None if self._current is None else self._current.scenario

    @property
    def prepared_scenario(self) -> PreparedScenario | None:
        """The current scene with its rest VRPs (36) and cost model (38) (None before reset).

        Pass it to :func:`dcm_gym.envs.build_observation` to observe other waypoints.
        """
        return self._current

    @property
    def waypoints(self) -> np.ndarray:
        """Copy of the current VRP waypoints V, (n, 3) in m, world frame."""
        if self._V is None:
            raise gym.error.ResetNeeded("VrpPlacementEnv.waypoints: call reset() first")
        return self._V.copy()

    def waypoints_after(self, action) -> np.ndarray:
        """The waypoints (n, 3) a step with ``action`` would give; g(V) is not evaluated.

        Raises:
            ResetNeeded: before reset. ShapeError, NonFiniteError: bad action.
        """
        if self._current is None:
            raise gym.error.ResetNeeded("VrpPlacementEnv.waypoints_after: call reset() first")
        step = as_float_array("action", action, self.action_space.shape)
        n = self._V.shape[0]
        delta = np.clip(step.reshape(self.max_waypoints, 3)[:n], -1.0, 1.0) * self.max_step
        return np.clip(self._V + delta, self._lower, self._upper)

    @property
    def cost(self) -> float:
        """g(V) of (38) at the current waypoints."""
        return float(self._cost)

    # ------------------------------------------------------------------ internals
    def _use(self, entry: PreparedScenario) -> None:
        """Make ``entry`` the current scene, with its padded geometry, template and box.

        Those depend only on the scene and the env's settings, so they are kept per prepared
        scene (weakly, :data:`_VIEWS_KEPT` of them, least recently used dropped): a one-step
        env resets to a new scene every step.
        """
        views = self._scene_views.get(id(entry))
        if views is None or views[0]() is not entry:
            geometry = stance_geometry(entry.scenario, self.layout)
            lower = entry.rest - self.region_half_extents
            upper = entry.rest + self.region_half_extents
            template = self.layout.template(geometry, entry.rest.shape[0])
            views = (weakref.ref(entry), geometry, template, lower, upper)
            self._scene_views[id(entry)] = views
            if len(self._scene_views) > _VIEWS_KEPT:
                self._scene_views.popitem(last=False)
        else:
            self._scene_views.move_to_end(id(entry))
        _, self._geometry, self._template, self._lower, self._upper = views
        self._current = entry

    def _set_waypoints(self, V: np.ndarray) -> None:
        breakdown = self._current.cost_model.evaluate(V)
        cost = float(breakdown.cost)
        if not np.isfinite(cost):  # pragma: no cover - the cost model never returns NaN
            raise FloatingPointError(f"g(V) is not finite ({cost}) for V = {V.tolist()}")
        self._V = V
        self._cost = cost
        self._fractions = np.asarray(breakdown.feasible_fractions, dtype=float)
        self._n_points = np.asarray(breakdown.n_points, dtype=int)

    def _observation(self) -> np.ndarray:
        # what build_observation(self._current, self._V, self.layout,
        # self.region_half_extents) gives, without re-validating the env's own arrays
        displacement = (self._V - self._current.rest) / self.region_half_extents
        return self.layout.fill(
            self._template, self._geometry, self._V, displacement, self._fractions, self._cost
        )

    def _info(self) -> dict[str, Any]:
        entry = self._current
        return {
            "g": float(self._cost),
            "g_start": float(entry.start_cost),
            "feasible_fractions": self._fractions.copy(),
            "n_points": self._n_points.copy(),
            "is_success": bool(self._cost <= self.success_threshold),
            "scenario": str(getattr(entry.scenario, "name", entry.key)),
            "V": self._V.copy(),
        }


def _checked_options(options) -> dict[str, Any]:
    """``reset``'s options as a dict with known keys, or an error naming ``options``."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InvalidArgumentError(
            f"options: expected None or a dict with the keys 'scenario' and/or 'V', got "
            f"{type(options).__name__} {options!r:.80}"
        )
    unknown = [key for key in options if key not in ("scenario", "V")]
    if unknown:
        raise InvalidArgumentError(
            f"options: unknown keys {unknown!r:.200}; expected 'scenario' and/or 'V'"
        )
    return dict(options)


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or int(value) != value or int(value) < 1:
        raise OutOfRangeError(f"{name}: must be an integer >= 1, got {short(value)}")
    return int(value)


def _positive_float(name: str, value) -> float:
    number = float(value)
    if not np.isfinite(number) or number <= 0.0:
        raise OutOfRangeError(f"{name}: must be finite and > 0, got {short(value)}")
    return number


def _positive_vector(name: str, value) -> np.ndarray:
    array = as_float_array(name, value)
    if array.shape not in ((), (3,)):
        raise ShapeError(f"{name}: expected a scalar or shape (3,), got shape {array.shape}")
    array = np.broadcast_to(array, (3,)).astype(float)
    if np.any(array <= 0.0):
        raise OutOfRangeError(f"{name}: every entry must be > 0 m, got {array.tolist()}")
    array.setflags(write=False)
    return array
