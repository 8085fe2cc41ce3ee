"""The trajectory figure and the evaluation figures leave pyplot and the global backend alone.

Run in a fresh interpreter (this process imported pyplot long ago): the backend is set to svg,
which none of the helpers would pick, so a ``matplotlib.use("Agg")`` anywhere would switch it,
and a pyplot figure anywhere would import ``matplotlib.pyplot``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_trajectory_and_evaluation_figures_leave_the_backend_alone(tmp_path):
    code = f"""
        import sys
        from pathlib import Path

        import matplotlib
        matplotlib.use("svg")

        from dcm_gym.dcm.examples import example_trajectory
        from dcm_gym.dcm.figures import plot_trajectory
        from dcm_gym.training.evaluate import summarize
        from dcm_gym.training.evaluation.figures import _figures

        out = Path({str(tmp_path)!r})
        plot_trajectory(example_trajectory(), out / "trajectory.png")
        rows = []
        for k, (group, name) in enumerate([("toro", "toro_hemisphere"), ("held_out", "r-1")]):
            for method, g in (("rest", 0.5), ("nelder_mead", 0.2)):
                rows.append(dict(
                    scenario=name, group=group, n_waypoints=7, method=method, g=g + k,
                    g_start=0.5, seconds=0.01, evaluations=3, best=method == "nelder_mead",
                    rollout_success=method == "rest", rollout_fell=False,
                    rollout_cause="" if method == "rest" else "slip",
                    durations_feasible=True, rollout_com_error_max=0.01, rollout_detail="",
                ))
        written = _figures(out, rows, summarize(rows, ("rest", "nelder_mead")), None)
        names = sorted(Path(f).name for f in written)
        assert names == ["g_bar.png", "g_vs_time.png", "rollout_success.png"], names
        assert all(Path(f).stat().st_size > 1000 for f in written)
        assert (out / "trajectory.png").stat().st_size > 1000
        print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
        """
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=ROOT,
        env=env,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.split() == ["svg", "False"]
