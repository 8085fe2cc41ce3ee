"""ControllerGains refuses a gain that is not a finite number >= 0, naming it."""

import math

import pytest

pytest.importorskip("pybullet")

from dcm_gym.errors import InvalidArgumentError  # noqa: E402
from dcm_gym.sim.controller import ControllerGains  # noqa: E402


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("swing_stiffness", math.nan),
        ("dcm_gain", -1.0),
        ("hold_damping", math.inf),
        ("foot_swing_scale", 0.0),
        ("friction_scale", "0.6"),
    ],
)
def test_bad_gain_raises_naming_the_field(field, value):
    with pytest.raises(InvalidArgumentError, match=field):
        ControllerGains(**{field: value})


def test_default_gains_are_accepted():
    gains = ControllerGains()
    assert gains.foot_swing_scale > 0.0
