"""What a rollout records: :class:`RolloutRecord` and the :class:`RolloutRecorder` that fills it.

The recorder owns the control loop's samples (times, measured and planned CoM and DCM, the
end boxes' normal forces, the schedule segment), its running metrics (the largest wrench-QP
residual, the loop's wall-clock and CPU time), its rendered frames, and turns them and the
:class:`~dcm_gym.sim.monitor.RolloutMonitor`'s verdict into the record: tracking errors, slip,
normal-force margin, unplanned contact, fall, success and failure events. The record sums
itself up as JSON, a CoM tracking plot and an animated GIF.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dcm_gym._atomic import atomic_path, save_figure
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.sim.monitor import (
    SUCCESS_COM_ERROR,
    SUCCESS_SLIP,
    SUCCESS_UNPLANNED_FORCE,
    FailureEvent,
    RolloutMonitor,
    primary_cause,
)

__all__ = ["RolloutRecord", "RolloutRecorder"]


@dataclass
class RolloutRecord:
    """Result of a rollout (world frame, SI units).

    Attributes:
        scenario: scenario name.
        time: recorded sample times (k,), s.
        com: measured whole-body CoM (k, 3), m.
        com_reference: planned CoM (k, 3), m.
        dcm: measured DCM ``x + b xdot`` (k, 3), m.
        dcm_reference: planned DCM (k, 3), m.
        normal_forces: limb -> measured total normal force of its end box (k,), N.
        segment: active schedule segment index (k,).
        com_error_rms: RMS of ``|com - com_reference|``, m.
        com_error_max: maximum of ``|com - com_reference|``, m.
        dcm_error_rms: RMS DCM error, m.
        dcm_error_max: maximum DCM error, m.
        max_slip: largest tangential displacement of a loaded contact from where it settled, m.
        min_normal_force: smallest measured normal force of a contact that should carry load
            (outside the force-blend windows), N; the normal-force margin.
        min_normal_force_ratio: ``min_normal_force`` divided by the robot weight.
        min_normal_force_contact: name of the contact where that minimum occurred.
        max_residual: largest wrench-QP residual norm (35) met by the controller, N.
        max_unplanned_force: largest normal force on the robot outside its planned contacts
            (a link other than an end box touching anything, or an end box touching a surface
            other than its contact), N; a swinging limb touching its target surface near the
            target (within 3 cm of its plane) in the second half of its swing (an early
            touch-down) is not counted.
        fell: True when the robot fell (CoM low, torso tilted or CoM error > 0.3 m).
        fall_time: time of the fall, s (``None`` if it did not fall).
        success: no fall, CoM error below 5 cm, slip below 2 cm and no unplanned contact force
            above 50 N.
        motion_duration: planned motion duration, s.
        simulated_seconds: simulated time, s.
        wall_seconds: wall-clock time of the simulation loop, s.
        cpu_seconds: CPU time of this process during the loop, s (steadier on shared machines).
        user_constraints: PyBullet user constraints in the world at the end (always 0: nothing
            fixes the robot to the world).
        frames: rendered RGB frames ``(h, w, 3)`` uint8 (empty unless requested).
        frame_fps: frames per simulated second.
        failures: every violated criterion as a :class:`~dcm_gym.sim.monitor.FailureEvent`
            (cause, limb or link, world body, time, DCM phase, swinging limbs, worst value),
            earliest first.
        disturbance: the :class:`~dcm_gym.sim.disturbance.Disturbance` the rollout ran under
            as a dict (push window in rollout time; empty without one).
        push_impulse: the push impulse applied to the torso, ``sum(F dt)`` over the steps it
            acted (3,), N s.
    """

    scenario: str
    time: np.ndarray
    com: np.ndarray
    com_reference: np.ndarray
    dcm: np.ndarray
    dcm_reference: np.ndarray
    normal_forces: dict
    segment: np.ndarray
    com_error_rms: float
    com_error_max: float
    dcm_error_rms: float
    dcm_error_max: float
    max_slip: float
    min_normal_force: float
    min_normal_force_ratio: float
    min_normal_force_contact: str
    max_residual: float
    max_unplanned_force: float
    fell: bool
    fall_time: float | None
    success: bool
    motion_duration: float
    simulated_seconds: float
    wall_seconds: float
    cpu_seconds: float
    user_constraints: int = 0
    frames: list = field(default_factory=list)
    frame_fps: float = 0.0
    failures: list[FailureEvent] = field(default_factory=list)
    disturbance: dict = field(default_factory=dict)
    push_impulse: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def primary_failure(self) -> FailureEvent | None:
        """The first event of the primary failure cause (None when the rollout succeeded)."""
        cause = self.failure_cause
        return next((e for e in self.failures if e.cause == cause), None) if cause else None

    @property
    def failure_cause(self) -> str:
        """Primary failure cause (``""`` when the rollout succeeded; see ``primary_cause``)."""
        return "" if self.success else primary_cause(self.failures)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.simulated_seconds / max(self.wall_seconds, 1e-12)

    def summary(self) -> dict:
        """JSON-serialisable metrics (no arrays)."""
        return {
            "scenario": self.scenario,
            "success": bool(self.success),
            "fell": bool(self.fell),
            "fall_time": self.fall_time,
            "com_error_rms_m": float(self.com_error_rms),
            "com_error_max_m": float(self.com_error_max),
            "dcm_error_rms_m": float(self.dcm_error_rms),
            "dcm_error_max_m": float(self.dcm_error_max),
            "max_slip_m": float(self.max_slip),
            "min_normal_force_N": float(self.min_normal_force),
            "min_normal_force_ratio": float(self.min_normal_force_ratio),
            "min_normal_force_contact": self.min_normal_force_contact,
            "max_qp_residual_N": float(self.max_residual),
            "max_unplanned_contact_force_N": float(self.max_unplanned_force),
            "motion_duration_s": float(self.motion_duration),
            "simulated_seconds": float(self.simulated_seconds),
            "wall_seconds": float(self.wall_seconds),
            "cpu_seconds": float(self.cpu_seconds),
            "user_constraints": int(self.user_constraints),
            "sim_seconds_per_wall_second": float(self.real_time_factor),
            "frames": len(self.frames),
            "failure_cause": self.failure_cause,
            "failures": [event.to_dict() for event in self.failures],
            "failure": None if self.primary_failure is None else self.primary_failure.to_dict(),
            "disturbance": dict(self.disturbance),
            "push_impulse_Ns": [float(v) for v in self.push_impulse],
        }

    def save_gif(self, path: Path | str) -> Path:
        """Write the frames as an animated GIF (needs frames; imageio)."""
        import imageio.v3 as iio

        if not self.frames:
            raise InvalidArgumentError("frames: this rollout recorded no frames (frame_fps=0)")
        path = Path(path)
        duration_ms = 1000.0 / max(self.frame_fps, 1e-6)
        with atomic_path(path) as temporary:  # never a partial GIF under the final name
            iio.imwrite(temporary, np.stack(self.frames), duration=duration_ms, loop=0)
        return path

    def plot(self, path: Path | str, title: str | None = None) -> Path:
        """Planned vs tracked CoM per axis over time (like the paper's Fig. 11), saved to path.

        Drawn on a :class:`matplotlib.figure.Figure` of its own (no pyplot, no global backend);
        see :meth:`figure`.
        """
        fig = self.figure(title)
        return save_figure(fig, Path(path), dpi=110)

    def figure(self, title: str | None = None):
        """The figure of :meth:`plot`: a fall is a red line; the primary failure a dashed line.

        The primary failure (:attr:`primary_failure`) is marked on every axis at its time and
        labelled with its cause, limb or link, body and phase on the error axis.
        """
        from matplotlib.figure import Figure

        fig = Figure(figsize=(7.0, 8.0))
        axes = fig.subplots(4, 1, sharex=True)
        for k, label in enumerate("xyz"):
            ax = axes[k]
            ax.plot(self.time, self.com_reference[:, k], "k--", lw=1.2, label="planned CoM")
            ax.plot(self.time, self.com[:, k], "C0", lw=1.2, label="tracked CoM (PyBullet)")
            ax.set_ylabel(f"{label} [m]")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="best", fontsize=8)
        err = np.linalg.norm(self.com - self.com_reference, axis=1)
        axes[3].plot(self.time, 100.0 * err, "C3", lw=1.0, label="CoM error")
        axes[3].set_ylabel("error [cm]")
        axes[3].set_xlabel("time [s]")
        axes[3].grid(alpha=0.3)
        if self.fell and self.fall_time is not None:
            for ax in axes:
                ax.axvline(self.fall_time, color="r", lw=0.8)
        failure = self.primary_failure
        if failure is not None:
            for ax in axes:
                ax.axvline(failure.time, color="m", ls="--", lw=1.0, gid="failure")
            where = " on ".join(part for part in (failure.limb, failure.body) if part)
            axes[3].annotate(
                f"{failure.cause}{': ' + where if where else ''} ({failure.stage})",
                xy=(failure.time, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(3, -12),
                textcoords="offset points",
                fontsize=7,
                color="m",
            )
        status = "success" if self.success else ("fell" if self.fell else "tracked, not success")
        fig.suptitle(
            title
            or f"{self.scenario}: CoM tracking ({status}, max {100 * self.com_error_max:.1f} cm)"
        )
        fig.tight_layout()
        return fig


class RolloutRecorder:
    """The samples and running metrics of one rollout loop, and the record made of them.

    Args:
        limbs: names of the limbs whose end-box normal forces are recorded.
        b: the robot's time constant, s (the measured DCM is ``x + b xdot``).
        every: physics steps per sample.
        time_step: physics step, s.
        frame_fps: frames per simulated second (0: none).
    """

    def __init__(
        self, limbs, b: float, every: int, time_step: float, frame_fps: float = 0.0
    ) -> None:
        self.b = b
        self.every = every
        self.time_step = time_step
        self.frame_fps = frame_fps
        self.time: list = []
        self.com: list = []
        self.com_reference: list = []
        self.dcm: list = []
        self.dcm_reference: list = []
        self.segment: list = []
        self.normal_forces: dict = {limb: [] for limb in limbs}
        self.max_residual = 0.0
        self.frames: list = []
        self.wall_seconds = 0.0
        self.cpu_seconds = 0.0
        self._next_frame = 0.0
        self._wall0 = self._cpu0 = 0.0
        self.push_impulse = np.zeros(3)

    def start(self) -> None:
        """Start the loop's wall-clock and CPU clocks."""
        self._wall0 = _time.perf_counter()
        self._cpu0 = _time.process_time()

    def stop(self) -> None:
        """Stop the clocks: the loop's wall-clock and CPU seconds."""
        self.wall_seconds = _time.perf_counter() - self._wall0
        self.cpu_seconds = _time.process_time() - self._cpu0

    def add_residual(self, residual: float) -> None:
        """Keep the largest wrench-QP residual norm met, N."""
        self.max_residual = max(self.max_residual, residual)

    def add_sample(self, t, state, com_reference, dcm_reference, segment: int, forces) -> None:
        """Record one sample: time, measured state, references, segment and normal forces."""
        self.time.append(t)
        self.com.append(state.com)
        self.com_reference.append(com_reference)
        self.dcm.append(state.com + self.b * state.com_velocity)
        self.dcm_reference.append(dcm_reference)
        self.segment.append(segment)
        for limb, values in self.normal_forces.items():
            values.append(forces[limb])

    def add_push(self, force) -> None:
        """Count one physics step of a push on the torso, N (3,)."""
        self.push_impulse = self.push_impulse + np.asarray(force, dtype=float) * self.time_step

    def frame_due(self, t: float) -> bool:
        """Whether a frame is to be rendered at time t (s)."""
        return self.frame_fps > 0 and t >= self._next_frame - 1e-12

    def add_frame(self, frame) -> None:
        """Keep a rendered frame; the next one is due a frame period later."""
        self.frames.append(frame)
        self._next_frame += 1.0 / self.frame_fps

    def record(
        self,
        scenario: str,
        monitor: RolloutMonitor,
        weight: float,
        duration: float,
        user_constraints: int,
        disturbance: dict | None = None,
    ) -> RolloutRecord:
        """The :class:`RolloutRecord` of the loop (after :meth:`stop`).

        Args:
            scenario: scenario name.
            monitor: the loop's monitor (its slip, forces, fall and failure events).
            weight: the robot's weight, N.
            duration: planned motion duration, s.
            user_constraints: PyBullet user constraints in the world at the end.
            disturbance: the disturbance's dict (None: no disturbance).
        """
        com = np.array(self.com)
        com_ref = np.array(self.com_reference)
        dcm = np.array(self.dcm)
        dcm_ref = np.array(self.dcm_reference)
        com_err = np.linalg.norm(com - com_ref, axis=1)
        dcm_err = np.linalg.norm(dcm - dcm_ref, axis=1)
        min_fn = monitor.min_normal_force
        min_fn = 0.0 if not np.isfinite(min_fn) else float(min_fn)
        com_max = float(com_err.max())
        failures = monitor.finish(np.array(self.time), com_err)
        success = (
            (not monitor.fell)
            and com_max < SUCCESS_COM_ERROR
            and monitor.max_slip < SUCCESS_SLIP
            and monitor.max_unplanned < SUCCESS_UNPLANNED_FORCE
        )
        return RolloutRecord(
            scenario=scenario,
            time=np.array(self.time),
            com=com,
            com_reference=com_ref,
            dcm=dcm,
            dcm_reference=dcm_ref,
            normal_forces={limb: np.array(v) for limb, v in self.normal_forces.items()},
            segment=np.array(self.segment, dtype=int),
            com_error_rms=float(np.sqrt(np.mean(com_err**2))),
            com_error_max=com_max,
            dcm_error_rms=float(np.sqrt(np.mean(dcm_err**2))),
            dcm_error_max=float(dcm_err.max()),
            max_slip=float(monitor.max_slip),
            min_normal_force=min_fn,
            min_normal_force_ratio=min_fn / weight,
            min_normal_force_contact=monitor.min_normal_force_contact,
            max_residual=float(self.max_residual),
            max_unplanned_force=float(monitor.max_unplanned),
            fell=monitor.fell,
            fall_time=monitor.fall_time,
            success=bool(success),
            failures=failures,
            motion_duration=float(duration),
            simulated_seconds=float(len(self.time) * self.every * self.time_step),
            wall_seconds=float(self.wall_seconds),
            cpu_seconds=float(self.cpu_seconds),
            user_constraints=user_constraints,
            frames=self.frames,
            frame_fps=float(self.frame_fps),
            disturbance=dict(disturbance or {}),
            push_impulse=self.push_impulse.copy(),
        )
