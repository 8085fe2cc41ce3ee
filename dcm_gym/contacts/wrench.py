"""The CoM wrench a stance must supply for a planned CoM motion (Section II, eq. (37))."""

from __future__ import annotations

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.contacts.robot import RobotModel
from dcm_gym.errors import InvalidArgumentError, ShapeError

__all__ = ["com_wrench"]


def com_wrench(x, v, robot: RobotModel) -> np.ndarray:
    """Contact wrench needed at the CoM, ``w = [m (x - v) / b^2 - m g; 0]``.

    From eq. (2), ``xddot = (x - v) / b^2``; the contacts supply ``m xddot - m g`` with
    ``g = [0, 0, -gravity]`` and zero torque about the CoM. At rest (``x = v``) this is the
    gravity compensation wrench ``[0, 0, m g, 0, 0, 0]``.

    Args:
        x: CoM position(s) in the world frame, in m, (3,) or (k, 3).
        v: VRP position(s) in m, (3,) or (k, 3); broadcast against ``x``.
        robot: the robot model (mass, b, gravity).

    Returns:
        Wrench(es) ``[f (N); tau (N m)]`` at the CoM in world axes: (6,) when both inputs are
        (3,), else (k, 6).

    Raises:
        ShapeError, NonFiniteError: bad ``x`` or ``v``.
    """
    if not isinstance(robot, RobotModel):
        raise InvalidArgumentError(f"robot: expected a RobotModel, got {type(robot).__name__}")
    xa = as_float_array("x", x)
    va = as_float_array("v", v)
    for name, a in (("x", xa), ("v", va)):
        if a.ndim not in (1, 2) or a.shape[-1] != 3:
            raise ShapeError(f"{name}: expected shape (3,) or (k, 3), got {a.shape}")
    if xa.ndim == 2 and va.ndim == 2 and xa.shape[0] != va.shape[0]:
        raise ShapeError(f"x and v: row counts differ ({xa.shape[0]} vs {va.shape[0]})")
    force = robot.mass * (xa - va) / robot.b**2
    force = force - robot.mass * robot.gravity_vector
    out = np.zeros(force.shape[:-1] + (6,))
    out[..., :3] = force
    return out
