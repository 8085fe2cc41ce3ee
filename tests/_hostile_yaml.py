"""Hostile scene files for tests/test_hostile_yaml.py, and the worker process that loads them.

A case is a scene file built from the shipped ``toro_hemisphere`` with one field replaced by a
hostile YAML fragment (an alias bomb, deep nesting, a huge number or string, binary data, a
recursive alias, ...), or a whole hostile file. The worker loads each file through the public
entry points in a fresh interpreter with an address-space limit, and prints one JSON line
per case: the error class and message, the seconds and the peak traced memory. A hang or a
runaway allocation in one case then fails the test instead of the machine.

Run as ``python -m tests._hostile_yaml CASES.json`` (the list written by :func:`write_cases`).
"""

from __future__ import annotations

import base64
import json
import random
import sys
from pathlib import Path

import yaml

SCENE = "toro_hemisphere"
PLACEHOLDER = "__HOSTILE__"

#: YAML paths of the fields a hostile value replaces (the schema's fields at every level).
FIELDS = (
    "name",
    "description",
    "seed",
    "robot",
    "robot.mass",
    "robot.reach.foot",
    "robot.reach.foot[1]",
    "interpolation",
    "t_min",
    "t_max",
    "contacts.c1",
    "contacts.c1.position",
    "contacts.c1.position[2]",
    "contacts.c1.normal[0]",
    "contacts.c1.half_extents",
    "contacts.c2.kind",
    "contacts.c3.friction",
    "stances",
    "stances[1]",
    "stances[1][2]",
    "waypoint_stances",
    "waypoint_stances[3]",
    "obstacles",
    "obstacles[0].center",
    "obstacles[0].radius",
    "obstacles[1].type",
    "extra_field",
)


def _bomb(levels: int = 9, width: int = 9) -> str:
    """A billion-laughs alias bomb written inline (flow style): width**levels items."""
    items = [f"&l0 [{', '.join(['lol'] * width)}]"]
    items += [f"&l{k} [{', '.join([f'*l{k - 1}'] * width)}]" for k in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def _dict_bomb(levels: int = 9, width: int = 9) -> str:
    """The same bomb made of mappings."""
    items = ["&m0 {" + ", ".join(f"k{j}: lol" for j in range(width)) + "}"]
    for k in range(1, levels):
        items.append(f"&m{k} {{" + ", ".join(f"k{j}: *m{k - 1}" for j in range(width)) + "}")
    return "[" + ", ".join(items) + "]"


def fragments(rng: random.Random) -> dict[str, str]:
    """Hostile values, each a flow-style YAML fragment that fits where a value goes."""
    noise = bytes(rng.randrange(256) for _ in range(96))
    return {
        "alias_bomb": _bomb(),
        "dict_bomb": _dict_bomb(),
        "recursive_alias": "&r [1, *r]",
        "deep_nesting": "[" * 40 + "1" + "]" * 40,
        "huge_integer": "9" * 5000,
        "huge_hex": "0x" + "f" * 90_000,
        "huge_float": "1." + "3" * 5000 + "e+5",
        "binary": f"!!binary {base64.b64encode(noise).decode()}",
        "bad_timestamp": "2001-13-45",
        "unknown_tag": "!python/object:os.system ls",
        "huge_string": '"' + "x" * 900_000 + '"',
        "wide_list": "[" + ", ".join(["0"] * 150_000) + "]",
    }


#: Fragments whose files are large (0.3-0.9 MB); the default run tries them on a few fields.
LARGE = ("huge_string", "wide_list", "huge_hex")


def _set(data, path: str, value) -> None:
    """Replace the value at a YAML path such as ``contacts.c1.position[2]`` (or add a key)."""
    parts: list = []
    for name in path.split("."):
        head, *indices = name.split("[")
        parts.append(head)
        parts += [int(i.rstrip("]")) for i in indices]
    node = data
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = value


def scene_text(field: str, fragment: str) -> str:
    """The shipped scene in flow style with ``field`` replaced by ``fragment``."""
    from dcm_gym import scenarios

    data = yaml.safe_load((scenarios.data_dir() / f"{SCENE}.yaml").read_text())
    _set(data, field, PLACEHOLDER)
    text = yaml.safe_dump(data, default_flow_style=True, width=10**9, sort_keys=False)
    assert text.count(PLACEHOLDER) == 1
    return text.replace(PLACEHOLDER, fragment)


def whole_files(rng: random.Random) -> dict[str, bytes]:
    """Hostile files as a whole: binary, too large, not YAML, several documents, ..."""
    base = scene_text("description", "ok").encode()
    return {
        "random_bytes": bytes(rng.randrange(256) for _ in range(4096)),
        "nul_bytes": base[:200] + b"\x00" * 64 + base[200:],
        "over_1mb": base + b"\n# " + b"x" * 1_000_001,
        "deep_flow_5000": b"a: " + b"[" * 5000 + b"]" * 5000,
        "two_documents": base + b"\n---\n" + base,
        "syntax_error": b"robot: {mass: [76.0\n",
        "empty": b"",
        "top_level_bomb": _bomb().encode(),
    }


def write_cases(folder: Path, seed: int, *, large_fields: int | None) -> list[dict]:
    """Write the case files into ``folder``; return their descriptions (for the worker).

    Args:
        folder: where the files go.
        seed: seed of the random bytes and of the fields the large fragments replace.
        large_fields: how many fields each large fragment replaces (None: every field).
    """
    rng = random.Random(seed)
    cases = []
    for kind, fragment in fragments(rng).items():
        fields = list(FIELDS)
        if kind in LARGE and large_fields is not None:
            fields = rng.sample(fields, large_fields)
        for field in fields:
            path = folder / f"{kind}-{len(cases)}.yaml"
            path.write_text(scene_text(field, fragment), encoding="utf-8")
            cases.append({"file": str(path), "kind": kind, "field": field, "entry": "load"})
    for kind, data in whole_files(rng).items():
        path = folder / f"{kind}.yaml"
        path.write_bytes(data)
        cases.append({"file": str(path), "kind": kind, "field": None, "entry": "load"})
    for kind in ("alias_bomb", "huge_string"):  # the env's own way in
        path = folder / f"env-{kind}.yaml"
        path.write_text(scene_text("description", fragments(rng)[kind]), encoding="utf-8")
        cases.append({"file": str(path), "kind": kind, "field": "description", "entry": "env"})
    return cases


def _run_case(case: dict):
    from dcm_gym import scenarios

    if case["entry"] == "env":
        import gymnasium as gym

        import dcm_gym  # noqa: F401 - registers the ids

        env = gym.make("dcm_gym/VrpPlacement-v0")
        try:
            env.reset(seed=0, options={"scenario": case["file"]})
        finally:
            env.close()
    else:
        scenarios.load(case["file"])


def main(argv: list[str]) -> None:
    """Load every case of the JSON list ``argv[0]``; one JSON line of results per case."""
    import resource
    import time
    import tracemalloc

    limit = 3 * 2**30  # a runaway case fails with MemoryError instead of taking the machine
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    cases = json.loads(Path(argv[0]).read_text())
    from dcm_gym import scenarios

    scenarios.load(SCENE)  # imports paid before the first timing
    if any(case["entry"] == "env" for case in cases):
        import gymnasium  # noqa: F401

    for case in cases:  # timed without tracemalloc, which slows allocation several times
        print(json.dumps({"start": case["file"]}), flush=True)
        started = time.perf_counter()
        try:
            _run_case(case)
            error, message = None, ""
        except BaseException as exc:  # noqa: BLE001 - reported to the test, which judges
            error, message = type(exc).__name__, str(exc)
        case.update(error=error, message=message[:2000], length=len(message))
        case["seconds"] = time.perf_counter() - started
    tracemalloc.start()
    for case in cases:  # the peak memory of each, in a second pass
        print(json.dumps({"start": case["file"], "pass": "memory"}), flush=True)
        tracemalloc.reset_peak()
        try:
            _run_case(case)
        except BaseException:  # noqa: BLE001, S110 - the first pass reported it
            pass
        case["peak_bytes"] = tracemalloc.get_traced_memory()[1]
        print(json.dumps(case), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
