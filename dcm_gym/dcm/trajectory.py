"""Multi-phase VRP, DCM and CoM trajectories of Section III."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import as_point, as_points, as_times, positive_scalar
from dcm_gym.dcm.interpolation import PolynomialInterpolation, as_interpolation
from dcm_gym.dcm.phase import coefficient_arrays
from dcm_gym.dcm.waypoints import validate_durations, waypoint_matrices
from dcm_gym.errors import ShapeError

__all__ = ["Trajectory", "TrajectorySample"]


@dataclass(frozen=True)
class TrajectorySample:
    """Trajectory values at k sample times (world frame, rows are samples).

    Attributes:
        time: sample times, in s, shape (k,).
        vrp: VRP v(t) of eq. (12), in m, (k, 3).
        dcm: DCM ξ(t) of eq. (14), in m, (k, 3).
        com: CoM x(t) of eq. (17), in m, (k, 3).
        com_velocity: ẋ = (ξ - x) / b from (1), in m/s, (k, 3).
        com_acceleration: ẍ = (x - v) / b² from (2), in m/s², (k, 3).
        dcm_velocity: ξ̇ = (ξ - v) / b from (3), in m/s, (k, 3).
        phase: index of the phase each sample falls in, (k,).
    """

    time: np.ndarray
    vrp: np.ndarray
    dcm: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    dcm_velocity: np.ndarray
    phase: np.ndarray


class Trajectory:
    """A DCM/CoM trajectory through n VRP waypoints (n - 1 transition phases).

    Args:
        V: VRP waypoints v_1..v_n as rows, in m, shape (n, 3), n >= 2.
        xi_f: DCM target point ξ_f (terminal constraint ξ_n = ξ_f, eq. 22), in m, (3,).
        x_s: CoM start point x_s (initial constraint x_1 = x_s, eq. 27), in m, (3,).
        durations: phase durations T_1..T_{n-1}, in s, each > 0.
        b: DCM time constant, in s, > 0.
        interp: VRP interpolation of eq. (12) (default smoothstep of order 5).
    """

    def __init__(self, V, xi_f, x_s, durations, b: float, interp=5) -> None:
        self.durations = validate_durations(durations)
        n = self.durations.size + 1
        self.V = as_points("V", V)
        if self.V.shape[0] != n:
            raise ShapeError(
                f"V: expected {n} waypoints (len(durations) + 1), got {self.V.shape[0]}"
            )
        self.xi_f = as_point("xi_f", xi_f)
        self.x_s = as_point("x_s", x_s)
        self.b = positive_scalar("b", b)
        self.interpolation: PolynomialInterpolation = as_interpolation(interp)
        self.dcm_matrix, self.com_matrix = waypoint_matrices(
            self.durations, self.b, self.interpolation
        )
        self.dcm_waypoints = self.dcm_matrix @ np.vstack([self.V, self.xi_f])
        self.com_waypoints = self.com_matrix @ np.vstack([self.V, self.xi_f, self.x_s])
        self.phase_start_times = np.concatenate(([0.0], np.cumsum(self.durations)))

    @property
    def n_waypoints(self) -> int:
        """Number of waypoints n."""
        return self.V.shape[0]

    @property
    def duration(self) -> float:
        """Total duration Σ T_i, in s."""
        return float(self.phase_start_times[-1])

    def _phase_index(self, times: np.ndarray) -> np.ndarray:
        """Index of the phase containing each time (the last phase owns the end time)."""
        inner = self.phase_start_times[1:-1]
        return np.searchsorted(inner, times, side="right")

    def _check_times(self, times) -> np.ndarray:
        return as_times("times", times, self.duration)

    def sample(self, times) -> TrajectorySample:
        """Evaluate VRP, DCM, CoM, CoM velocity and acceleration at the given times.

        Args:
            times: times since the start of the motion, in s, each in [0, duration].

        Returns:
            A :class:`TrajectorySample` with (k, 3) arrays.
        """
        times = self._check_times(times)
        phase = self._phase_index(times)
        period = self.durations[phase]
        u = np.clip((times - self.phase_start_times[phase]) / period, 0.0, 1.0)
        dcm_c, com_c = coefficient_arrays(u, period / self.b, self.interpolation)
        v0, v_t = self.V[phase], self.V[phase + 1]
        xi_t, x0 = self.dcm_waypoints[phase + 1], self.com_waypoints[phase]
        f = self.interpolation(u)[:, None]
        vrp = (1.0 - f) * v0 + f * v_t
        dcm = dcm_c[0][:, None] * v0 + dcm_c[1][:, None] * v_t + dcm_c[2][:, None] * xi_t
        com = (
            com_c[0][:, None] * v0
            + com_c[1][:, None] * v_t
            + com_c[2][:, None] * xi_t
            + com_c[3][:, None] * x0
        )
        return TrajectorySample(
            time=times,
            vrp=vrp,
            dcm=dcm,
            com=com,
            com_velocity=(dcm - com) / self.b,
            com_acceleration=(com - vrp) / self.b**2,
            dcm_velocity=(dcm - vrp) / self.b,
            phase=phase,
        )

    def __repr__(self) -> str:
        return (
            f"Trajectory(n_waypoints={self.n_waypoints}, duration={self.duration:.3f} s, "
            f"b={self.b:.4f} s, interp={self.interpolation!r})"
        )
