"""The evaluation's gap to the best-known g: summary statistics by hand arithmetic."""

from __future__ import annotations

import pytest

from dcm_gym.training.evaluate import SOLVED_GAP, markdown_table, summarize


def test_summary_reports_the_gap_to_the_best_known_g():
    rows = []
    for scene, known, gs in [
        ("a", 0.0, (0.0, 0.5)),
        ("b", 0.2, (0.2005, 0.3)),
        ("c", 1.0, (1.5, 1.0)),
    ]:
        for method, g in zip(("nelder_mead", "cmaes"), gs, strict=True):
            rows.append(
                {
                    "scenario": scene,
                    "group": "hard",
                    "method": method,
                    "g": g,
                    "seconds": 1.0,
                    "evaluations": 10,
                    "best": False,
                    "best_known_g": known,
                    "gap": g - known,
                }
            )
    summary = summarize(rows, ["nelder_mead", "cmaes"], group="hard")
    assert summary["nelder_mead"]["mean_gap"] == pytest.approx((0.0 + 0.0005 + 0.5) / 3)
    assert summary["nelder_mead"]["solved_to_best"] == pytest.approx(2 / 3)  # 0.0005 <= 1e-3
    assert summary["cmaes"]["mean_gap"] == pytest.approx((0.5 + 0.1 + 0.0) / 3)
    assert summary["cmaes"]["solved_to_best"] == pytest.approx(1 / 3)
    assert SOLVED_GAP == 1e-3
    table = markdown_table(summary)
    assert "gap to best-known g" in table and "| 67 % |" in table
