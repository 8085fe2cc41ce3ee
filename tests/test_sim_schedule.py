"""Contact-to-limb assignment of the whole-body controller's schedule."""

import numpy as np
import pytest

from dcm_gym import scenarios
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError
from dcm_gym.sim.schedule import LimbSchedule, schedule_from_switch_times


def _names(mapping):
    return {limb: c.name for limb, c in mapping.items()}


def test_toro_hemisphere_assignment_and_swings():
    scenario = scenarios.load("toro_hemisphere")
    segments = schedule_from_switch_times(scenario.stances, [0.5, 1.0, 1.7], 2.2)
    schedule = LimbSchedule(segments, np.zeros(3))
    assert _names(schedule.assignment[0]) == {"right_leg": "c1", "left_leg": "c2"}
    assert _names(schedule.assignment[1])["left_arm"] == "c3"  # the support is on the left
    assert _names(schedule.assignment[3])["right_leg"] == "c4"
    swings = {(s.limb, s.origin.name if s.origin else None, s.target.name) for s in schedule.swings}
    assert swings == {("left_arm", None, "c3"), ("right_leg", "c1", "c4")}
    foot = next(s for s in schedule.swings if s.limb == "right_leg")
    assert (foot.start, foot.end) == (1.0, 1.7)
    assert schedule.swing_at("right_leg", 1.2) is foot
    assert schedule.swing_at("right_leg", 1.8) is None


def test_flat_walk_alternates_legs():
    scenario = scenarios.load("flat_walk")
    k = len(scenario.stances)
    segments = schedule_from_switch_times(scenario.stances, np.arange(1, k) * 0.5, k * 0.5)
    schedule = LimbSchedule(segments, np.zeros(3))
    for mapping in schedule.assignment:
        for limb, contact in mapping.items():
            side = "left" if contact.position[1] > 0 else "right"
            assert limb == f"{side}_leg"
    assert [s.limb for s in schedule.swings] == ["right_leg", "left_leg"] * 2


def test_schedule_rejects_bad_segments():
    scenario = scenarios.load("flat_walk")
    stance = scenario.stances[0]
    with pytest.raises(InvalidArgumentError, match="at least one"):
        LimbSchedule([], np.zeros(3))
    with pytest.raises(OutOfRangeError, match="start at 0"):
        LimbSchedule([(0.1, 1.0, stance)], np.zeros(3))
    with pytest.raises(InvalidArgumentError, match="Stance"):
        LimbSchedule([(0.0, 1.0, "stance")], np.zeros(3))
    with pytest.raises(OutOfRangeError):
        schedule_from_switch_times(scenario.stances[:2], [2.0], 1.0)
