"""Hostile scene files end fast, small and with a ScenarioError naming the file and the field.

Every case of :mod:`tests._hostile_yaml` (alias bombs, deep nesting, huge numbers and strings,
binary, recursive aliases, at every field of a scene, and hostile files as a whole) is loaded
in a worker process; each must raise ``ScenarioError`` within 2 s and 200 MB of traced
memory, with a message that starts with the file name, names the field it was placed at and
stays short. The default run tries the large fragments on a few fields picked by a printed
seed; the slow run tries every fragment on every field.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests import _hostile_yaml

ROOT = Path(__file__).resolve().parents[1]
SECONDS = 2.0
PEAK_BYTES = 200 * 2**20
MESSAGE_CHARS = 1000


def _load_all(cases: list[dict], folder: Path, timeout: float) -> list[dict]:
    listing = folder / "cases.json"
    listing.write_text(json.dumps(cases))
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    command = [sys.executable, "-m", "tests._hostile_yaml", str(listing)]
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, cwd=ROOT, env=env
        )
        output, code = done.stdout, done.returncode
    except subprocess.TimeoutExpired as exc:
        output = (exc.stdout or b"").decode() if isinstance(exc.stdout, bytes) else exc.stdout
        output, code = output or "", "timeout"
    lines = [json.loads(line) for line in output.splitlines() if line.startswith("{")]
    results = [line for line in lines if "start" not in line]
    if len(results) != len(cases):
        started = [line["start"] for line in lines if "start" in line]
        last = started[-1] if started else None
        raise AssertionError(
            f"worker ended ({code}) after {len(results)} of {len(cases)} cases; "
            f"last started: {last}"
        )
    return results


def _problems(results: list[dict]) -> list[str]:
    problems = []
    for r in results:
        name = Path(r["file"]).name
        label = f"{r['kind']} at {r['field'] or 'the whole file'} ({name})"
        if r["error"] != "ScenarioError":
            problems.append(f"{label}: {r['error']}: {r['message'][:300]}")
            continue
        if r["seconds"] > SECONDS:
            problems.append(f"{label}: {r['seconds']:.2f} s > {SECONDS} s")
        if r["peak_bytes"] > PEAK_BYTES:
            problems.append(f"{label}: peak {r['peak_bytes'] / 2**20:.0f} MB > 200 MB")
        if r["length"] > MESSAGE_CHARS or "\n" in r["message"]:
            problems.append(f"{label}: message of {r['length']} characters or several lines")
        message = r["message"]
        if not message.startswith(f"{name}: ") and name not in message:
            problems.append(f"{label}: message does not name the file: {message[:200]}")
        if r["field"] is not None and f": {r['field']}" not in message:
            problems.append(f"{label}: message does not name the field: {message[:200]}")
    return problems


def _check(tmp_path: Path, seed: int, large_fields: int | None, timeout: float) -> None:
    print(f"hostile YAML seed: {seed}")
    cases = _hostile_yaml.write_cases(tmp_path, seed, large_fields=large_fields)
    started = time.perf_counter()
    results = _load_all(cases, tmp_path, timeout)
    problems = _problems(results)
    slowest = max(results, key=lambda r: r["seconds"])
    print(
        f"{len(results)} cases in {time.perf_counter() - started:.1f} s; slowest "
        f"{slowest['kind']} at {slowest['field']}: {slowest['seconds']:.3f} s"
    )
    assert not problems, f"seed {seed}: " + "\n".join(problems)


def test_hostile_scene_files_end_fast_with_a_scenario_error(tmp_path):
    seed = int.from_bytes(os.urandom(2), "little")
    _check(tmp_path, seed, large_fields=2, timeout=120)


@pytest.mark.slow
def test_hostile_scene_files_every_fragment_at_every_field(tmp_path):
    _check(tmp_path, 1, large_fields=None, timeout=540)  # 334 cases, about 80 s


def test_the_bounds_are_named_in_the_errors(tmp_path):
    """Each bound's message says what was refused and the limit, at the field."""
    from dcm_gym import scenarios
    from dcm_gym.errors import ScenarioError

    expected = {
        "alias_bomb": r"toro\.yaml: description\[\d+\]\[\d+\]: YAML aliases expand to more "
        r"than 50000 values",
        "deep_nesting": r"toro\.yaml: description(\[0\])+: nested deeper than 32 levels",
        "huge_integer": r"toro\.yaml: description: a number of 5000 characters \(at most 100\)",
        "huge_string": r"toro\.yaml: description: a value of 900000 characters",
        "recursive_alias": r"toro\.yaml: description\[1\]: alias \*r is inside its own anchor",
        "bad_timestamp": r"toro\.yaml: description: cannot be read \(month must be in 1\.\.12\)",
    }
    import random

    made = _hostile_yaml.fragments(random.Random(0))
    path = tmp_path / "toro.yaml"
    for kind, pattern in expected.items():
        path.write_text(_hostile_yaml.scene_text("description", made[kind]))
        with pytest.raises(ScenarioError, match=pattern):
            scenarios.scenario_from_yaml(path)
    path.write_bytes(b"# " + b"x" * 1_000_001)
    with pytest.raises(ScenarioError, match=r"toro\.yaml: larger than the limit of 1000000"):
        scenarios.scenario_from_yaml(path)


def test_aliases_within_the_bound_still_load(tmp_path):
    """A scene that repeats a normal and a size through aliases loads like the written-out one."""
    from dcm_gym import scenarios

    text = (scenarios.data_dir() / "toro_hemisphere.yaml").read_text()
    first = text.index("normal: [0, 0, 1]")
    aliased = text[:first] + "normal: &up [0, 0, 1]" + text[first + len("normal: [0, 0, 1]") :]
    aliased = aliased.replace("normal: [0, 0, 1]", "normal: *up")
    assert aliased.count("*up") == 3
    path = tmp_path / "aliased.yaml"
    path.write_text(aliased)
    mine = scenarios.scenario_from_yaml(path)
    shipped = scenarios.load("toro_hemisphere")
    for name, contact in shipped.contacts.items():
        assert mine.contacts[name].rotation.tolist() == contact.rotation.tolist()
    assert mine.waypoint_stances.tolist() == [0, 0, 1, 1, 2, 3, 3]


def _bounded(function, *args):
    """Seconds and peak traced bytes of one call."""
    import tracemalloc

    tracemalloc.start()
    started = time.perf_counter()
    try:
        result = function(*args)
    finally:
        seconds = time.perf_counter() - started
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return result, seconds, peak


def test_short_and_in_range_never_walk_a_huge_value():
    """A 9**7-leaf alias bomb (full repr: 33 MB) prints and is refused in ms and kilobytes."""
    from dcm_gym._validation import PhysicalRange, in_range, short
    from dcm_gym.errors import InvalidArgumentError

    bomb: list = ["lol"] * 9
    for _ in range(6):
        bomb = [bomb] * 9  # 9**7 leaves, a few dozen list objects
    loop: list = [1]
    loop.append(loop)
    for value in (bomb, loop, 10**20000, "x" * 10**7, b"y" * 10**7, {i: bomb for i in range(9)}):
        text, seconds, peak = _bounded(short, value, 80)
        assert len(text) <= 80 and seconds < 0.1 and peak < 2**20, (text, seconds, peak)
    assert short(bomb).startswith("[[[[")
    assert short(10**20000) == "<int of 66439 bits>"
    assert short("abc") == "'abc'"
    assert short([1, 2.5, None]) == "[1, 2.5, None]"

    def refuse(value):
        with pytest.raises(InvalidArgumentError, match="mass: expected a number") as info:
            in_range("mass", value, PhysicalRange(1.0, 1000.0, "kg"))
        return str(info.value)

    for value in (bomb, [bomb], {"a": bomb}):
        message, seconds, peak = _bounded(refuse, value)
        assert len(message) < 200 and seconds < 0.1 and peak < 2**20, (seconds, peak)
    assert in_range("mass", [[76.0]], PhysicalRange(1.0, 1000.0, "kg")) == 76.0
