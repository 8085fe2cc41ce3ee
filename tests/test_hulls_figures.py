"""Smoke test of the Section IV figures (Figs. 5-7) used by the demo."""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.hulls.figures import write_hull_figures


def test_write_hull_figures(tmp_path):
    summary = write_hull_figures(tmp_path / "figs")
    for key in ("fig_trajectory", "fig_2d"):
        assert summary[key].exists() and summary[key].stat().st_size > 10_000
    assert 0.0 < summary["volume_ratio"] < 1.0
    assert summary["volume_ratio"] == pytest.approx(
        summary["waypoint2_hull_volume"] / summary["trajectory_hull_volume"]
    )
    assert summary["fig6_vertices"] == 5
    assert summary["waypoint2_samples_inside"]
    assert summary["waypoint_hull_volumes"][0] == 0.0  # H_x1 = {x_s}


def test_flat_example_uses_areas(tmp_path):
    V = [[0, 0, 0.9], [0, -0.1, 0.9], [0.2, -0.1, 0.9], [0.3, 0.1, 0.9], [0.5, 0.0, 0.9]]
    summary = write_hull_figures(tmp_path, {"V": V, "durations": 0.5, "order": 3})
    assert 0.0 < summary["volume_ratio"] < 1.0
    assert np.isfinite(summary["volume_ratio"])


def test_bad_example(tmp_path):
    with pytest.raises(InvalidArgumentError, match="unknown"):
        write_hull_figures(tmp_path, {"V": np.zeros((4, 3)), "speed": 1})
    with pytest.raises(ValueError, match="V"):
        write_hull_figures(tmp_path, {"V": np.zeros((4, 2))})
