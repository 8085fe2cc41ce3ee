"""Fuzz tests (issue 13): malformed scenes and random, extreme env actions.

- Malformed scenes: valid scenario dicts (the shipped YAMLs and a small two-stance scene) are
  mutated (keys dropped or added, values replaced by wrong types, NaN, inf, 1e308, 1e-308, 0,
  negative numbers, huge lists, strings, nested junk) and loaded. Only a ``DcmGymError`` may
  escape; a scene that loads must give finite rest VRPs (36) and a finite g(V_ini) in [0, n].
- Env: random scenes (shipped and generated), three env settings, uniform, out-of-space and
  non-finite actions, and malformed reset options. Only ``DcmGymError`` may escape, NaN/inf
  actions and bad options must raise it (a refused step changes nothing), every observation
  lies in the observation space, rewards are finite, and each step moves the waypoints by the
  plain definition ``clip(V + clip(a, -1, 1) max_step, V_ini - h, V_ini + h)``.

The default suite runs a short version of each (derandomized, so it is reproducible); the
``slow`` marker runs the long versions (1e5 env steps) with fresh random draws. Every run
counts its outcomes and fails when one side was never reached (no scene refused, or none
loaded and costed). The env fuzz prints its seed and names it in every failure; set
``DCM_GYM_TEST_SEED_ENV_FUZZ_LONG`` (or ``..._SHORT``) to replay one.
"""

import copy
import itertools
import math
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dcm_gym import planning, scenarios
from dcm_gym._validation import short
from dcm_gym.envs import VrpPlacementEnv
from dcm_gym.errors import DcmGymError
from tests._seeds import seed_for

SMALL = yaml.safe_load(
    """
name: small
robot: {mass: 76.0, delta_z: 0.9, reach: {foot: [0.55, 1.1], hand: [0.15, 0.85]}}
interpolation: {order: 3}
t_min: 0.1
t_max: 10.0
seed: 1
contacts:
  a: {kind: foot, position: [0, -0.1, 0], normal: [0, 0, 1], half_extents: [0.11, 0.05],
      friction: 0.7}
  b: {kind: foot, position: [0, 0.1, 0], rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
      half_extents: [0.11, 0.05], max_normal_force: 1500.0}
  h: {kind: hand, position: [0.25, 0.4, 0.9], normal: [0, 0, 1], yaw: 0.3}
stances: [[a, b], [a, b, h], [b, h]]
waypoint_stances: [0, 0, 1, 2]
obstacles:
  - {type: sphere, center: [0.3, -0.1, 0.0], radius: 0.15}
  - {type: box, center: [0.25, 0.4, 0.85], half_extents: [0.15, 0.06, 0.05]}
"""
)
BASES = {"small": SMALL} | {
    name: yaml.safe_load((scenarios.data_dir() / f"{name}.yaml").read_text())
    for name in scenarios.names()
}
SPECIAL = [
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    1e-308,
    -1e-308,
    5e-324,
    0.0,
    -0.0,
    -1.0,
    1.0,
    2**63,
    10**400,
    -(2**70),
]
KEYS = ["mass", "radius", "friction", "type", "kind", "order", "foot", "colour", "", "0"]
MAX_COSTED_WAYPOINTS = 12  # g(V_ini) of larger scenes is too slow for a fuzz example

leaves = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(),
    st.integers(),
    st.booleans(),
    st.none(),
    st.text(max_size=8),
    st.sampled_from(KEYS),
)
junk = st.recursive(
    leaves,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(
            st.one_of(st.sampled_from(KEYS), st.text(max_size=4)), children, max_size=3
        ),
    ),
    max_leaves=8,
)
HUGE = {
    "zeros": lambda: [0] * 100_000,
    "floats": lambda: [1.0] * 10_000,
    "stances": lambda: [["a", "b"]] * 10_000,
    "string": lambda: "x" * 1_000_000,
    "mapping": lambda: {str(k): k for k in range(10_000)},
    "nested": lambda: [[[[[[[[0]]]]]]]] * 1000,
}
#: Values on or near the edges of the accepted ranges: scenes that still load, but are extreme.
EDGES = [1e-3, 1e-2, 0.1, 3.0, 10.0, 60.0, 100.0, 999.0, 1000.0, -1000.0, 1e6, 1e-9, 1e308]
OPERATIONS = ["drop", "replace", "scale", "special", "add_key", "huge", "repeat", "retype"]
OPERATIONS += ["nudge"] * 4  # most nudged scenes load: they test the computations


#: A list or mapping with more items than this is one value to mutate, not a tree to walk:
#: "huge" and "repeat" values (1e5 zeros, shared sublists repeated 30 times, twice over) have
#: millions of paths, and listing them all once took a worker to 23 GB (an OOM kill in CI).
MAX_WALKED_ITEMS = 64
#: "repeat" keeps a list at most this long.
MAX_REPEATED_ITEMS = 10_000


def _paths(node, prefix=()):
    """Every path (tuple of keys / indices) into a nested dict/list, the root included.

    The items of a list or mapping longer than :data:`MAX_WALKED_ITEMS` are not walked.
    """
    yield prefix
    if isinstance(node, dict) and len(node) <= MAX_WALKED_ITEMS:
        for key, value in node.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list) and len(node) <= MAX_WALKED_ITEMS:
        for index, value in enumerate(node):
            yield from _paths(value, (*prefix, index))


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _get(node, path):
    for key in path:
        node = node[key]
    return node


def _set(data, path, value):
    if not path:
        return value
    _get(data, path[:-1])[path[-1]] = value
    return data


def _scaled(number, factor: float):
    """``number * factor``; an int too large for a float (an earlier "huge" mutation) stays
    huge instead of raising OverflowError in the generator."""
    try:
        return number * factor
    except OverflowError:
        return number


def _mutate(data, draw):
    """Apply one random mutation to ``data`` (a deep copy) and return the result."""
    paths = list(_paths(data))
    operation = draw(st.sampled_from(OPERATIONS))
    if operation == "nudge":  # a number of the scene, so that most nudged scenes still load
        paths = [p for p in paths if _is_number(_get(data, p))] or paths
    path = draw(st.sampled_from(paths))
    target = _get(data, path)
    if operation == "drop" and path:
        parent = _get(data, path[:-1])
        del parent[path[-1]]
        return data
    if operation == "scale" and _is_number(target):
        factor = draw(st.sampled_from([0.0, -1.0, 1e-6, 1e6, 1e308, -1e308, math.nan]))
        return _set(data, path, _scaled(target, factor))
    if operation == "nudge" and _is_number(target):
        if draw(st.booleans()):
            return _set(data, path, _scaled(target, draw(st.floats(0.5, 2.0))))
        return _set(data, path, draw(st.sampled_from(EDGES)))
    if operation == "special":
        return _set(data, path, draw(st.sampled_from(SPECIAL)))
    if operation == "add_key" and isinstance(target, dict):
        key = draw(st.one_of(st.sampled_from(KEYS), st.integers(-3, 3), st.text(max_size=4)))
        target[key] = draw(junk)
        return data
    if operation == "huge":
        return _set(data, path, HUGE[draw(st.sampled_from(sorted(HUGE)))]())
    if operation == "repeat" and isinstance(target, list):
        times = min(draw(st.integers(0, 30)), MAX_REPEATED_ITEMS // max(len(target), 1))
        return _set(data, path, target * times)
    if operation == "retype":
        if isinstance(target, dict):
            return _set(data, path, list(target.values()))
        if isinstance(target, list):
            return _set(data, path, {str(k): v for k, v in enumerate(target)})
        return _set(data, path, str(target))
    return _set(data, path, draw(junk))


@st.composite
def malformed_scenes(draw):
    """A shipped or small scenario dict with 1 to 3 random mutations."""
    data = copy.deepcopy(BASES[draw(st.sampled_from(sorted(BASES)))])
    for _ in range(draw(st.integers(1, 3))):
        data = _mutate(data, draw)
    return data


def _clear_error(exc, bad_input: bool = True) -> None:
    """A refusal has a short message that says something; bad input is a ValueError subclass
    (a solver that gives up on a loaded scene may raise another DcmGymError, SolverError)."""
    if bad_input:
        assert isinstance(exc, ValueError), f"bad input is a ValueError subclass: {exc!r}"
    assert 0 < len(str(exc)) < 2000, "the message stays short even for huge inputs"


def _check_loaded(scenario) -> str:
    """A scene that loads gives finite rest VRPs and a finite g(V_ini) in [0, n].

    Returns what was checked: ``"costed"`` (rest VRPs and g), ``"no cost"`` (rest VRPs; g
    refused with a clear error), ``"no rest"`` (the rest VRPs refused with a clear error) or
    ``"too big"`` (loaded and valid, more than MAX_COSTED_WAYPOINTS waypoints to cost).
    """
    assert isinstance(scenario, scenarios.Scenario)
    if scenario.n_waypoints > MAX_COSTED_WAYPOINTS:
        return "too big"
    try:
        rest = planning.rest_vrps(scenario)
    except DcmGymError as exc:  # e.g. a stance with no rest CoM: a clear error, not a NaN
        _clear_error(exc, bad_input=False)
        return "no rest"
    assert rest.shape == (scenario.n_stances, 3) and np.all(np.isfinite(rest))
    V = planning.initial_waypoints(scenario)
    assert V.shape == (scenario.n_waypoints, 3) and np.all(np.isfinite(V))
    try:
        g = planning.cost(V, scenario)
    except DcmGymError as exc:
        _clear_error(exc, bad_input=False)
        return "no cost"
    assert isinstance(g, float) and math.isfinite(g) and 0.0 <= g <= scenario.n_waypoints
    return "costed"


def _load_then_check(data, via_yaml: bool) -> str:
    """``"refused"`` (a clear DcmGymError on load) or what :func:`_check_loaded` checked."""
    try:
        if via_yaml:
            with tempfile.TemporaryDirectory() as folder:
                path = Path(folder) / "fuzz.yaml"
                path.write_text(yaml.safe_dump(data, sort_keys=False))
                scenario = scenarios.scenario_from_yaml(path)
        else:
            scenario = scenarios.scenario_from_dict(data, where="fuzz")
    except DcmGymError as exc:
        _clear_error(exc)
        return "refused"
    return _check_loaded(scenario)


FUZZ_SETTINGS = {
    "deadline": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}


def _fuzz_scenes(examples: int, derandomize: bool) -> Counter:
    """Run the malformed-scene property; return how many examples ended in each outcome."""
    outcomes: Counter = Counter()

    @settings(max_examples=examples, derandomize=derandomize, **FUZZ_SETTINGS)
    @given(malformed_scenes(), st.booleans())
    def check(data, via_yaml):
        outcomes[_load_then_check(data, via_yaml)] += 1

    check()
    return outcomes


def test_mutation_paths_stay_bounded_on_huge_shared_values():
    """The mutator lists every path of a scene; "huge" and "repeat" values (shared sublists
    repeated, 1e5 zeros) must not make that list explode (it once took a worker to 23 GB)."""
    zeros = HUGE["zeros"]()
    data = copy.deepcopy(SMALL)
    data["stances"] = [[zeros] * 30] * 30  # 9e7 leaves if walked
    data["contacts"]["a"]["position"] = HUGE["nested"]()
    paths = list(itertools.islice(_paths(data), 100_000))  # the unbounded walk stops here
    assert len(paths) < 5000, len(paths)
    assert ("stances",) in paths and ("contacts", "a", "position") in paths


def test_malformed_scenes_raise_only_dcm_gym_errors():
    outcomes = _fuzz_scenes(150, derandomize=True)
    # both sides were exercised: scenes refused, and scenes that loaded and were costed
    # (at this derandomized draw 139 and 11)
    assert outcomes["refused"] >= 30 and outcomes["costed"] >= 5, outcomes


@pytest.mark.slow
def test_malformed_scenes_raise_only_dcm_gym_errors_long():
    outcomes = _fuzz_scenes(1000, derandomize=False)
    assert outcomes["refused"] >= 200 and outcomes["costed"] >= 20, outcomes


# Every leaf of SMALL (and every list / mapping) set to each of these, one at a time.
SWEEP_VALUES = [
    *SPECIAL,
    "x",
    None,
    True,
    [],
    {},
    [1.0, 2.0],
    "huge",
    "extra keys",
]


@pytest.mark.parametrize("value", SWEEP_VALUES, ids=lambda v: short(v, 24))
def test_every_field_of_a_small_scene_set_to_a_bad_value(value):
    """A plain sweep: each field of SMALL in turn set to ``value``, then loaded and costed.

    ``"huge"`` is a list of 1e5 zeros; ``"extra keys"`` adds the unknown keys ``1`` and
    ``"zz"`` to every mapping instead.
    """
    outcomes: Counter = Counter()
    for path in _paths(SMALL):
        data = copy.deepcopy(SMALL)
        if value == "extra keys":
            target = _get(data, path)
            if not isinstance(target, dict):
                continue
            target.update({1: 0.0, "zz": [0.0]})
        elif not path:
            continue
        else:
            data = _set(data, path, HUGE["zeros"]() if value == "huge" else copy.deepcopy(value))
        try:
            outcomes[_load_then_check(data, via_yaml=False)] += 1
        except AssertionError as exc:
            raise AssertionError(f"{path} = {short(value)}: {exc}") from None
        except Exception as exc:
            raise AssertionError(f"{path} = {short(value)}: {type(exc).__name__}: {exc}") from exc
    assert sum(outcomes.values()) >= 10, outcomes  # the sweep reached the fields
    assert outcomes["refused"] >= 1, outcomes  # and a bad value is refused somewhere


@st.composite
def mangled_yaml_text(draw):
    """A shipped YAML file's bytes with a slice cut out and random bytes put in."""
    text = (scenarios.data_dir() / f"{draw(st.sampled_from(scenarios.names()))}.yaml").read_bytes()
    start = draw(st.integers(0, len(text)))
    stop = draw(st.integers(start, min(len(text), start + 40)))
    insert = draw(
        st.one_of(
            st.binary(max_size=12),
            st.sampled_from([b": ", b"[", b"\n  - ", b"&a *a", b"[" * 20_000, b"{a: " * 5000]),
        )
    )
    return text[:start] + insert + text[stop:]


def _load_text_then_check(raw: bytes) -> str:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "mangled.yaml"
        path.write_bytes(raw)
        try:
            scenario = scenarios.scenario_from_yaml(path)
        except DcmGymError as exc:
            _clear_error(exc)
            return "refused"
    return _check_loaded(scenario)


def _fuzz_texts(examples: int, derandomize: bool) -> Counter:
    outcomes: Counter = Counter()

    @settings(max_examples=examples, derandomize=derandomize, **FUZZ_SETTINGS)
    @given(mangled_yaml_text())
    def check(raw):
        outcomes[_load_text_then_check(raw)] += 1

    check()
    return outcomes


def test_mangled_yaml_files_raise_only_dcm_gym_errors():
    outcomes = _fuzz_texts(40, derandomize=True)
    assert outcomes["refused"] >= 5 and outcomes["costed"] >= 5, outcomes  # 29 and 11 here


@pytest.mark.slow
def test_mangled_yaml_files_raise_only_dcm_gym_errors_long():
    outcomes = _fuzz_texts(1000, derandomize=False)
    assert outcomes["refused"] >= 100 and outcomes["costed"] >= 50, outcomes


# ----------------------------------------------------------------------------- env fuzz

EXTREMES = np.array([1e6, -1e6, 1e30, -1e30, 3.4e38, -3.4e38, 1.0000001, -1.0000001, 1e308])


#: Env arguments: the defaults, a large step with a tight observation bound (the clip of the
#: relative contact positions binds), and a small region with a small position scale.
ENV_SETTINGS = [
    {},
    {"max_step": 0.3, "position_bound": 0.3},
    {"region_half_extents": 0.05, "position_scale": 0.2, "max_step": [0.01, 0.02, 0.05]},
]


BAD_RESET_OPTIONS = [
    "junk",
    5,
    ["scenario"],
    {"scenario": "no_such_scene"},
    {"scenario": 5},
    {"scenario": {"robot": 1}},
    {"V": "x"},
    {"V": np.full((7, 3), np.nan)},
    {"V": np.zeros((1, 3))},
    {"colour": 1},
]


def _random_action(rng, env, kind: str):
    shape = env.action_space.shape
    if kind == "uniform":
        return rng.uniform(-1.0, 1.0, shape).astype(np.float32)
    if kind == "extreme":  # finite but outside the Box: clipped to [-1, 1]
        action = rng.uniform(-1.0, 1.0, shape)
        mask = rng.random(shape) < 0.5
        action[mask] = rng.choice(EXTREMES, mask.sum())
        return action if rng.random() < 0.5 else action.tolist()
    if kind == "corner":
        return rng.choice([-1.0, 1.0], shape).astype(np.float32)
    action = rng.uniform(-1.0, 1.0, shape)
    action[rng.integers(shape[0])] = rng.choice([np.nan, np.inf, -np.inf])
    return action.astype(rng.choice([np.float32, np.float64]))


def _env_fuzz(n_steps: int, pool: list, seed: int) -> dict:
    """Run ``n_steps`` random steps; return counts of what happened (for the asserts)."""
    rng = np.random.default_rng(seed)
    envs = [VrpPlacementEnv(scenario=pool, **kwargs) for kwargs in ENV_SETTINGS]
    env = envs[0]
    counts = {"steps": 0, "refused": 0, "clipped": 0, "episodes": 0}
    kinds = ["uniform"] * 6 + ["extreme"] * 2 + ["corner", "nonfinite"]
    V0 = V = None
    t = 0
    while counts["steps"] < n_steps:
        if V is None or t >= 20:
            if rng.random() < 0.05:  # a malformed reset is refused with a DcmGymError
                junk = BAD_RESET_OPTIONS[int(rng.integers(len(BAD_RESET_OPTIONS)))]
                with pytest.raises(DcmGymError, match="options"):
                    env.reset(seed=0, options=junk)
                counts["refused"] += 1
            options = None
            if rng.random() < 0.2:
                options = {"scenario": pool[int(rng.integers(len(pool)))]}
            env = envs[int(rng.integers(len(envs)))]
            space, h = env.observation_space, env.region_half_extents
            obs, info = env.reset(seed=int(rng.integers(2**31)), options=options)
            assert space.contains(obs) and np.all(np.isfinite(obs))
            V0 = info["V"].copy()
            np.testing.assert_allclose(
                V0, planning.initial_waypoints(env.scenario), atol=1e-12, err_msg="V_ini"
            )
            V, t = V0.copy(), 0
            counts["episodes"] += 1
        kind = kinds[int(rng.integers(len(kinds)))]
        action = _random_action(rng, env, kind)
        if kind == "nonfinite":
            with pytest.raises(DcmGymError, match="action"):
                env.step(action)
            counts["refused"] += 1
            np.testing.assert_array_equal(env.waypoints, V)  # a refused step changes nothing
            continue
        obs, reward, terminated, truncated, info = env.step(action)
        counts["steps"] += 1
        t += 1
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1, 3)[: V.shape[0]], -1, 1)
        counts["clipped"] += int(kind == "extreme")
        V = np.clip(V + a * env.max_step, V0 - h, V0 + h)
        np.testing.assert_allclose(info["V"], V, rtol=0, atol=1e-9)
        assert obs.dtype == np.float32 and space.contains(obs), f"obs outside space: {kind}"
        assert np.all(np.isfinite(obs))
        assert type(reward) is float and math.isfinite(reward)
        assert reward == -info["g"] and -V.shape[0] <= reward <= 0.0
        assert type(terminated) is bool and type(truncated) is bool
        if terminated:
            V = None
    for each in envs:
        each.close()
    return counts


def _seeded_env_fuzz(n_steps: int, pool: list, seed: int) -> dict:
    """:func:`_env_fuzz` with the seed in every failure's message."""
    try:
        counts = _env_fuzz(n_steps, pool, seed)
    except AssertionError as exc:
        raise AssertionError(f"env fuzz seed {seed}: {exc}") from exc
    except Exception as exc:
        raise AssertionError(f"env fuzz seed {seed}: {type(exc).__name__}: {exc}") from exc
    counts["seed"] = seed
    return counts


def test_env_fuzz_short():
    """2e3 random steps over the shipped scenes and a few generated ones."""
    pool = scenarios.names() + ["random-3", scenarios.held_out(1)[0]]
    counts = _seeded_env_fuzz(2_000, pool, seed_for("env_fuzz_short", 0))
    assert counts["refused"] > 100 and counts["clipped"] > 200 and counts["episodes"] > 50, counts


@pytest.mark.slow
def test_env_fuzz_long():
    """1e5 random steps over every shipped scene and 30 generated ones (training, held out)."""
    pool = (
        scenarios.names()
        + [f"random-{seed}" for seed in scenarios.training_seeds(15, seed=int(1e5))]
        + scenarios.held_out(15, seed=3)
    )
    # fresh entropy unless DCM_GYM_TEST_SEED_ENV_FUZZ_LONG is set; printed and in the messages
    counts = _seeded_env_fuzz(100_000, pool, seed_for("env_fuzz_long", None))
    assert counts["refused"] > 5_000 and counts["episodes"] > 3_000, counts
