"""DCM/CoM trajectory library (paper Sections II-III), numpy/scipy only."""

from dcm_gym.dcm.interpolation import PolynomialInterpolation, Smoothstep, as_interpolation
from dcm_gym.dcm.phase import PhaseCoefficients, coefficient_arrays, phase_coefficients
from dcm_gym.dcm.time_constant import GRAVITY, time_constant
from dcm_gym.dcm.trajectory import Trajectory, TrajectorySample
from dcm_gym.dcm.waypoints import (
    boundary_coefficients,
    waypoint_matrices,
    waypoint_matrices_batch,
)

__all__ = [
    "GRAVITY",
    "PhaseCoefficients",
    "PolynomialInterpolation",
    "Smoothstep",
    "Trajectory",
    "TrajectorySample",
    "as_interpolation",
    "boundary_coefficients",
    "coefficient_arrays",
    "phase_coefficients",
    "time_constant",
    "waypoint_matrices",
    "waypoint_matrices_batch",
]
