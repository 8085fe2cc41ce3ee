"""Import layering: the planning layers load without the RL/sim stack, and ``import dcm_gym``
registers the Gymnasium ids without importing Gymnasium (registered when it is imported).

Each check runs in a fresh interpreter, since this process has long imported everything.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("gymnasium", "pybullet", "torch", "stable_baselines3")
IDS = ("dcm_gym/VrpPlacement-v0", "dcm_gym/VrpPlacementOneStep-v0")


def _run(code: str, *, cwd: Path = ROOT, timeout: float = 180) -> str:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=env,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_planning_layers_import_without_gymnasium_pybullet_torch_or_sb3():
    out = _run(
        f"""
        import sys
        import dcm_gym.dcm, dcm_gym.hulls, dcm_gym.contacts, dcm_gym.planning
        print(sorted(m for m in {HEAVY!r} if m in sys.modules))
        """
    )
    assert out.strip() == "[]"


def test_import_dcm_gym_then_gymnasium_registers_the_ids():
    out = _run(
        f"""
        import sys
        import dcm_gym
        assert "gymnasium" not in sys.modules
        import gymnasium as gym
        assert all(env_id in gym.registry for env_id in {IDS!r})
        env = gym.make("dcm_gym/VrpPlacement-v0")
        print(env.spec.id, env.spec.max_episode_steps)
        env.close()
        # the hook is gone and Gymnasium keeps its own loader
        assert not any(hasattr(f, "_dcm_gym_registration_hook") for f in sys.meta_path)
        assert type(gym.__loader__).__name__ == type(gym.__spec__.loader).__name__
        assert "Registering" not in type(gym.__loader__).__name__
        """
    )
    assert out.split() == ["dcm_gym/VrpPlacement-v0", "20"]


def test_import_gymnasium_then_dcm_gym_registers_the_ids():
    out = _run(
        f"""
        import sys
        import gymnasium as gym
        import dcm_gym
        assert all(env_id in gym.registry for env_id in {IDS!r})
        assert not any(hasattr(f, "_dcm_gym_registration_hook") for f in sys.meta_path)
        env = gym.make("dcm_gym/VrpPlacementOneStep-v0", scenario="toro_hemisphere")
        print(env.spec.id, env.spec.max_episode_steps)
        """
    )
    assert out.split() == ["dcm_gym/VrpPlacementOneStep-v0", "1"]


def test_registration_survives_submodule_imports_and_lookups():
    # a find_spec look-up does not spend the hook, a submodule import registers like the
    # package, a reload of dcm_gym does not stack hooks, and another finder that asks the
    # import system back (as wrapping hooks do) neither recurses nor loses the registration
    _run(
        f"""
        import importlib, importlib.util, sys, warnings
        warnings.simplefilter("error")

        class AsksBack:
            calls = 0

            def find_spec(self, name, path=None, target=None):
                if name != "gymnasium":
                    return None
                AsksBack.calls += 1
                sys.meta_path.remove(self)
                try:
                    return importlib.util.find_spec(name)
                finally:
                    sys.meta_path.insert(1, self)

        import dcm_gym.dcm
        sys.meta_path.insert(1, AsksBack())
        importlib.reload(dcm_gym)
        hooks = [f for f in sys.meta_path if hasattr(f, "_dcm_gym_registration_hook")]
        assert len(hooks) == 1, sys.meta_path
        assert importlib.util.find_spec("gymnasium") is not None
        assert "gymnasium" not in sys.modules
        from gymnasium import spaces
        import gymnasium as gym
        assert all(env_id in gym.registry for env_id in {IDS!r})
        assert AsksBack.calls >= 1
        """
    )


def test_module_colon_id_form_of_gymnasium_make():
    out = _run(
        """
        import gymnasium as gym
        env = gym.make("dcm_gym:dcm_gym/VrpPlacement-v0")
        print(env.spec.id)
        """
    )
    assert out.strip() == "dcm_gym/VrpPlacement-v0"


def test_spawned_worker_that_imports_dcm_gym_then_gymnasium(tmp_path):
    script = tmp_path / "spawned.py"
    script.write_text(
        textwrap.dedent(
            """
            import sys

            import dcm_gym  # noqa: F401  (re-run in the spawned child, before gymnasium)


            def child():
                fresh = "gymnasium" not in sys.modules
                import gymnasium as gym

                return fresh, gym.make("dcm_gym/VrpPlacement-v0").spec.id


            if __name__ == "__main__":
                import multiprocessing as mp

                with mp.get_context("spawn").Pool(1) as pool:
                    print(*pool.apply(child))
            """
        )
    )
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, str(script)],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=tmp_path,
        env=env,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.split() == ["True", "dcm_gym/VrpPlacement-v0"]


@pytest.mark.parametrize("how", ["none_in_sys_modules", "no_finder_finds_it"])
def test_dcm_gym_without_gymnasium_installed(how):
    block = (
        'sys.modules["gymnasium"] = None'
        if how == "none_in_sys_modules"
        else textwrap.dedent(
            """
            class Missing:
                def find_spec(self, name, path=None, target=None):
                    if name.partition(".")[0] == "gymnasium":
                        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
                    return None

            sys.meta_path.insert(0, Missing())
            """
        )
    )
    out = _run(
        "import sys\n"
        + block
        + textwrap.dedent(
            """
            import dcm_gym, dcm_gym.dcm, dcm_gym.planning
            for _ in range(2):  # a failed import leaves nothing behind that recurses
                try:
                    import gymnasium
                except ModuleNotFoundError:
                    print("missing")
            """
        )
    )
    assert out.split() == ["missing", "missing"]


def test_a_failing_registration_warns_and_leaves_gymnasium_importable():
    out = _run(
        """
        import warnings
        import dcm_gym._registration as registration

        def broken():
            raise RuntimeError("boom")

        registration.register_envs = broken
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            import gymnasium
        print(gymnasium.__name__, [str(w.message).split(" (")[0] for w in caught])
        """
    )
    assert out.strip() == ("gymnasium ['dcm_gym could not register its Gymnasium environments']")


def test_figure_helpers_leave_pyplot_and_the_global_backend_alone(tmp_path):
    # svg: a backend none of them would pick; matplotlib.use("Agg") anywhere would switch it,
    # and a pyplot figure anywhere would import matplotlib.pyplot
    out = _run(
        f"""
        import sys
        from pathlib import Path
        from types import SimpleNamespace

        import matplotlib
        matplotlib.use("svg")
        import numpy as np

        from dcm_gym import scenarios
        from dcm_gym.jobs.baseline import _write_figures
        from dcm_gym.scenarios.plot import plot_cost_history, plot_scenario
        from dcm_gym.training.baselines import _curve_figure

        out = Path({str(tmp_path)!r})
        s = scenarios.load("toro_hemisphere")
        V = np.array([c.position for c in s.contacts.values()])[[0, 0, 1, 1, 2, 3, 3]]
        V = V + [0, 0, 0.9]
        fig, _ = plot_scenario(s, {{"V": V}}, hull_points=[V[:3], V[3:]])
        fig.savefig(out / "s.png")
        fig, _ = plot_cost_history({{"nm": np.array([0.5, 0.4, 0.4])}}, paper=(0.5, 0.42))
        fig.savefig(out / "h.png")
        curve = dict(
            train_steps=list(range(1, 41)),
            train_return=list(np.linspace(-1, 0, 40)),
            eval_steps=[10, 40],
            eval_return=[-0.8, -0.2],
        )
        _curve_figure(out / "c.png", ["ppo"], {{"ppo": {{"curve": curve, "label": "PPO"}}}})
        result = SimpleNamespace(
            method="nelder_mead", V=V, history=np.array([0.5, 0.4]), initial_cost=0.5, cost=0.4
        )
        model = SimpleNamespace(hull_points=lambda V: [V[:3], V[3:]])
        files = _write_figures(s, V, result, model, out)
        assert len(files) == 3 and all(Path(f).stat().st_size > 1000 for f in files)
        assert all((out / n).stat().st_size > 1000 for n in ("s.png", "h.png", "c.png"))
        print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
        """
    )
    assert out.split() == ["svg", "False"]
