"""The disk cache key depends on every module the preparation runs (issues 21, 22).

The dependency set is computed from the import graph; these tests hold it against what a
preparation actually executes (a profile in a fresh process), change each module's digest in
turn, and edit real source files.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dcm_gym import planning, scenarios
from dcm_gym.planning import scene, scene_cache
from dcm_gym.planning.scene_cache import inputs

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "dcm_gym"
DEPENDENCIES = scene_cache.dependencies()
SEED = scenarios.training_seeds(1, 5)[0]


def _key(scenario):
    return scene_cache.content_key(scenario, planning.scenario_feasibility(scenario))


def test_the_modules_the_issue_names_are_dependencies():
    # the hull bounds call dcm.boundary_coefficients; every module validates with _validation
    for name in (
        "dcm_gym.dcm.interpolation",
        "dcm_gym._validation",
        "dcm_gym.hulls.bounds",
        "dcm_gym.contacts.polytope",
        "dcm_gym.planning.rest",
        "dcm_gym.planning.costmodel.model",
    ):
        assert name in DEPENDENCIES
    # and the set stays within the layers that prepare a scene
    assert not [n for n in DEPENDENCIES if n.split(".")[1:2] in (["envs"], ["sim"], ["training"])]


_PROFILE = """
import json, sys
from dcm_gym import scenarios
from dcm_gym.planning import scene
built = [scenarios.load("toro_hemisphere"), scenarios.generate({seed})]
files = set()

def profile(frame, event, arg):
    if event == "call":
        files.add(frame.f_code.co_filename)

sys.setprofile(profile)
for k, scenario in enumerate(built):
    scene.prepared(f"k{{k}}", lambda s=scenario: s)
sys.setprofile(None)
print(json.dumps(sorted(files)))
"""


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_every_module_a_cold_preparation_runs_is_a_dependency(tmp_path):
    # independent truth: the files whose code runs while two scenes are prepared from scratch
    # (a fresh interpreter: nothing cached), with the disk cache on (its own code runs too)
    env = {
        **os.environ,
        "OPENBLAS_NUM_THREADS": "1",
        "PYTHONPATH": str(ROOT),
        scene_cache.ENV_DIR: str(tmp_path),
        scene_cache.ENV_SWITCH: "1",
    }
    code = textwrap.dedent(_PROFILE.format(seed=scenarios.training_seeds(1, 11)[0]))
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(list((tmp_path / "scenes").glob("*.npz"))) == 2  # both were built and stored
    ran = set()
    for filename in json.loads(done.stdout.splitlines()[-1]):
        path = Path(filename).resolve()
        if PACKAGE in path.parents:
            ran.add(_module_name(path))
    # a scenario's own methods (scenarios.scenario) are its content, which the key holds
    ran = {name for name in ran if not name.startswith("dcm_gym.scenarios")}
    assert len(ran) >= 30, sorted(ran)  # the profile saw the preparation
    assert "dcm_gym.dcm.interpolation" in ran and "dcm_gym.planning.rest_qp" in ran
    assert sorted(ran - set(DEPENDENCIES)) == []


@pytest.mark.parametrize("module", DEPENDENCIES)
def test_each_dependency_digest_changes_the_key(monkeypatch, module):
    scenario = scenarios.load("toro_hemisphere")
    key = _key(scenario)
    digests = inputs.module_digests()
    digests[module] = "0" * 64
    monkeypatch.setitem(inputs._MEMO, "modules", digests)
    assert _key(scenario) != key


def _edited(monkeypatch, module: str) -> None:
    """Stand for a checkout where ``module``'s source was edited (a comment added)."""
    target = inputs._module_file(module, PACKAGE)
    real = inputs._read_source

    def read(path):
        source = real(path)
        return source + b"\n# edited\n" if Path(path) == target else source

    monkeypatch.setattr(inputs, "_read_source", read)
    monkeypatch.delitem(inputs._MEMO, "modules", raising=False)  # digests read again


@pytest.mark.parametrize(
    "module", ["dcm_gym.dcm.interpolation", "dcm_gym._validation", "dcm_gym.planning.rest"]
)
def test_edited_source_is_not_served_the_old_entry(disk_cache, monkeypatch, module):
    import dcm_gym.planning.rest as rest

    scene.prepared("k", _fresh)
    (old,) = disk_cache.glob("*.npz")
    solves = []
    real_solve = rest.solve_rest_vrps

    def solve(*args, **kwargs):
        solves.append(1)
        return real_solve(*args, **kwargs)

    monkeypatch.setattr(rest, "solve_rest_vrps", solve)
    # unchanged code: the entry is served (no solve)
    scene.clear_cache()
    scene.prepared("k", _fresh)
    assert solves == []
    # one edited module: another key, the scene rebuilt and stored beside the old entry
    _edited(monkeypatch, module)
    scene.clear_cache()
    scene.prepared("k", _fresh)
    assert solves == [1]
    assert sorted(p.name for p in disk_cache.glob("*.npz")) == sorted([old.name, _new_name()])


def _fresh():
    return scenarios.generate(SEED)  # a new object: nothing cached on it


def _new_name() -> str:
    return f"{_key(_fresh())}.npz"
