"""Roll a planned DCM/CoM motion out in PyBullet and record how well it was tracked.

:func:`simulate` builds the world of a scenario (ground, obstacles as static bodies, supports
under raised contacts, each surface with its scenario friction), places the humanoid on the
first stance with its CoM at the plan's start point (the only pose reset, before the first
step), then orchestrates: the :class:`~dcm_gym.sim.controller.WholeBodyController` tracks at
every control step, its :class:`~dcm_gym.sim.limbs.LimbPlanner` plans the swings, and the
:class:`~dcm_gym.sim.monitor.RolloutMonitor` judges. It returns a :class:`RolloutRecord`: CoM
and DCM tracking errors, contact slip, the minimum measured normal force of the contacts that
should be loaded, unplanned contact on any link, fall detection, a success flag, the failure
events with their causes and optional frames.
:func:`rollout_plan` does the same for a :class:`~dcm_gym.planning.durations_plan.DurationPlan`.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.dcm import Trajectory
from dcm_gym.errors import InvalidArgumentError, NonFiniteError
from dcm_gym.sim.client import Simulation
from dcm_gym.sim.controller import ControllerGains, WholeBodyController
from dcm_gym.sim.disturbance import Disturbance
from dcm_gym.sim.humanoid import Humanoid, HumanoidSpec, rotation_error
from dcm_gym.sim.limbs import LimbPlanner
from dcm_gym.sim.monitor import (
    SUCCESS_COM_ERROR,
    SUCCESS_SLIP,
    SUCCESS_UNPLANNED_FORCE,
    FailureEvent,
    RolloutMonitor,
    primary_cause,
)
from dcm_gym.sim.schedule import LimbSchedule
from dcm_gym.sim.world import build_world, ground_height, surface_frictions

__all__ = [
    "RolloutRecord",
    "simulate",
    "rollout_plan",
    "segments_from_plan",
    "build_world",
    "ground_height",
    "surface_frictions",
    "SUCCESS_COM_ERROR",
]

#: Height above its first contact at which a free limb starts when it can reach there, m.
HOVER_HEIGHT = 0.08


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
            (cause, limb or link, world body, time, worst value), earliest first.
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
        }

    def save_gif(self, path: Path | str) -> Path:
        """Write the frames as an animated GIF (needs frames; imageio)."""
        import imageio.v3 as iio

        if not self.frames:
            raise InvalidArgumentError("frames: this rollout recorded no frames (frame_fps=0)")
        path = Path(path)
        duration_ms = 1000.0 / max(self.frame_fps, 1e-6)
        iio.imwrite(path, np.stack(self.frames), duration=duration_ms, loop=0)
        return path

    def plot(self, path: Path | str, title: str | None = None) -> Path:
        """Planned vs tracked CoM per axis over time (like the paper's Fig. 11), saved to path."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(4, 1, figsize=(7.0, 8.0), sharex=True)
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
        status = "success" if self.success else ("fell" if self.fell else "tracked, not success")
        fig.suptitle(
            title
            or f"{self.scenario}: CoM tracking ({status}, max {100 * self.com_error_max:.1f} cm)"
        )
        fig.tight_layout()
        path = Path(path)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return path


def segments_from_plan(plan) -> list:
    """``(start, end, stance)`` segments of a DurationPlan's contact schedule."""
    try:
        schedule = plan.contact_schedule
    except AttributeError:
        raise InvalidArgumentError(
            f"plan: expected a DurationPlan with a contact_schedule, got {type(plan).__name__}"
        ) from None
    return [(s.start, s.end, s.stance) for s in schedule]


#: Start guesses (proximal roll, proximal pitch) of the hover IK, rad.
_IK_STARTS = (
    (0.0, 0.0),
    (1.2, 0.0),
    (-1.2, 0.0),
    (0.0, 1.0),
    (0.0, -1.0),
    (1.2, -1.0),
    (-1.2, -1.0),
    (0.0, -1.6),
    (0.5, -1.6),
    (-0.5, -1.6),
)


def _hover_ik(humanoid: Humanoid, limb: str, base, q, hovers, rot) -> np.ndarray:
    """Joint vector with ``limb`` at the first reachable hover point, else hanging."""
    for hover in hovers:
        out, ok = _hover_ik_point(humanoid, limb, base, q, hover, rot)
        if ok:
            return out
    return out


def _hover_ik_point(humanoid: Humanoid, limb: str, base, q, hover, rot):
    """IK of one hover point from several starts: (joint vector, reached within 5 mm).

    Among the starts that reach the point, the solution farthest from the joint limits wins
    (a limb at its limits cannot follow its path, and flips through odd configurations).
    """
    idx = humanoid.limb_joints[limb]
    lower, upper = humanoid.joint_lower[idx], humanoid.joint_upper[idx]
    best, best_score = None, (False, -np.inf, -np.inf)
    for roll, pitch in _IK_STARTS:
        start = np.array(q, dtype=float)
        start[idx] = 0.0
        start[idx[1]], start[idx[2]] = roll, pitch
        trial = humanoid.solve_limb_ik(limb, base, start, hover, rot)
        humanoid.reset_configuration(base, trial)
        point, frame = humanoid.end_pose(humanoid.read_state(), limb)
        error = float(np.linalg.norm(point - hover)) + 0.1 * float(
            np.linalg.norm(rotation_error(rot, frame))
        )
        margin = float(np.min(np.minimum(trial[idx] - lower, upper - trial[idx])))
        score = (error < 0.005, margin if error < 0.005 else -error, -error)
        if score > best_score:
            best, best_score = trial, score
    out = np.array(q, dtype=float)
    ok = best_score[0]
    out[idx] = best[idx] if ok else 0.0
    return out, ok


def _initial_pose(humanoid: Humanoid, schedule: LimbSchedule, x_start: np.ndarray) -> None:
    """Put the contact limbs of the first segment on their contacts with the CoM at x_start.

    Free limbs that make a contact later start hovering :data:`HOVER_HEIGHT` above it when
    they can reach there (else they hang). This is the only pose reset, before the first step.
    """
    spec = humanoid.spec
    base = x_start + np.array([0.0, 0.0, spec.hip_height + spec.torso_offset - spec.com_height])
    q = np.zeros(humanoid.n_joints)
    holding = schedule.assignment[0]
    hovering = {}
    for limb, runs in schedule.intervals.items():
        if limb not in holding and runs:
            target = runs[0].contact
            hovering[limb] = (
                [
                    np.asarray(target.position) + height * np.asarray(target.normal)
                    for height in (HOVER_HEIGHT, 0.5 * HOVER_HEIGHT, 0.25 * HOVER_HEIGHT)
                ],
                np.asarray(target.rotation),
            )
    for _ in range(8):
        for limb, contact in holding.items():
            q = humanoid.solve_limb_ik(limb, base, q, contact.position, contact.rotation)
        for limb, (hovers, rot) in hovering.items():
            q = _hover_ik(humanoid, limb, base, q, hovers, rot)
        humanoid.reset_configuration(base, q)
        shift = x_start - humanoid.read_state().com
        if np.linalg.norm(shift) < 1e-5:
            break
        base = base + shift
    humanoid.reset_configuration(base, q)
    state = humanoid.read_state()
    for limb, contact in holding.items():
        point, _ = humanoid.end_pose(state, limb)
        if np.linalg.norm(point - np.asarray(contact.position)) > 0.01:
            raise InvalidArgumentError(
                f"trajectory: the start CoM {np.round(x_start, 3).tolist()} is out of reach of "
                f"contact {contact.name!r} for the {limb.replace('_', ' ')}"
            )


def _camera_yaw(scenario, trajectory) -> float:
    """Camera yaw (deg): from the side opposite tall walls, else from the side of the hands."""
    middle = float(np.mean(trajectory.com_waypoints[:, 1]))
    walls = 0.0
    for obstacle in getattr(scenario, "obstacles", []) or []:
        centre = np.asarray(obstacle.get("center", (0.0, 0.0, 0.0)), dtype=float)
        half = np.asarray(obstacle.get("half_extents", (0.0, 0.0, 0.0)), dtype=float)
        if obstacle.get("type") == "box" and centre[2] + half[2] > 1.2:
            walls += np.sign(centre[1] - middle)
    if walls == 0.0:
        hands = [c.position[1] for st in scenario.stances for c in st if c.kind == "hand"]
        walls = -np.sign(np.mean(hands) - middle) if hands else 1.0
    return 30.0 if walls > 0 else 140.0


def _initial_velocity(humanoid: Humanoid, schedule: LimbSchedule, velocity: np.ndarray) -> None:
    """Start with the plan's CoM velocity: the torso translates, contact limbs stay at rest.

    The leg (and contact arm) joint velocities cancel the torso's motion at the contacts; free
    limbs move with the torso. Before the first step only.
    """
    holding = schedule.assignment[0]
    base = np.array(velocity, dtype=float)
    for _ in range(4):
        state = humanoid.read_state()
        qd = np.zeros(humanoid.n_joints)
        for limb in holding:
            idx = humanoid.limb_joints[limb]
            point, _ = humanoid.end_pose(state, limb)
            jac = humanoid.limb_jacobian(state, limb, point)
            qd[idx] = np.linalg.lstsq(jac, -np.concatenate([base, np.zeros(3)]), rcond=None)[0]
        humanoid.reset_velocity(base, qd)
        error = velocity - humanoid.read_state().com_velocity
        if np.linalg.norm(error) < 1e-6:
            break
        base = base + error


def _check_reach(trajectory, schedule: LimbSchedule, robot, margin: float = 0.15) -> None:
    """Reject a trajectory whose CoM leaves the reach of the stance active at a sample."""
    times = np.linspace(0.0, trajectory.duration, max(int(trajectory.duration / 0.01) + 1, 2))
    com = trajectory.sample(times).com
    reach = robot.reach
    for t, x in zip(times, com, strict=True):
        for contact in schedule.stances[schedule.segment_index(t)]:
            dist = float(np.linalg.norm(x - np.asarray(contact.position)))
            lo, hi = reach.get(contact.kind, (0.0, np.inf))
            if dist > hi + margin:
                raise InvalidArgumentError(
                    f"trajectory: at t={t:.2f} s the CoM {np.round(x, 3).tolist()} is "
                    f"{dist:.2f} m from contact {contact.name!r}, beyond the {contact.kind} reach "
                    f"{hi:.2f} m of the active stance"
                )


def simulate(
    scenario,
    trajectory: Trajectory,
    segments,
    *,
    hold: float = 0.5,
    time_step: float = 1e-3,
    gains: ControllerGains | None = None,
    seed: int | None = 0,
    initial_offset_std: float = 0.002,
    frame_fps: float = 0.0,
    frame_size: tuple[int, int] = (320, 240),
    record_every: int = 5,
    control_every: int = 2,
    check_reach: bool = True,
    start_moving: bool = True,
    disturbance: Disturbance | None = None,
) -> RolloutRecord:
    """Run a planned motion on the humanoid in PyBullet.

    Args:
        scenario: the scenario (``stances``, ``robot``, ``obstacles``, ``name``).
        trajectory: the planned DCM/CoM trajectory.
        segments: ``(start, end, stance)`` triples covering ``[0, trajectory.duration]``
            (see :func:`segments_from_plan` and
            :func:`~dcm_gym.sim.schedule.schedule_from_switch_times`).
        hold: extra simulated time after the motion, holding the final reference, s.
        time_step: physics and control step, s (1 ms default).
        gains: controller gains.
        seed: seed of the initial CoM offset (same seed, same rollout).
        initial_offset_std: standard deviation of the initial CoM offset from the plan's start
            point, m (0 for none).
        frame_fps: frames rendered per simulated second (0: none).
        frame_size: ``(width, height)`` of rendered frames, pixels.
        record_every: record every k-th physics step.
        control_every: run the controller every k-th physics step (torques held in between).
        check_reach: reject trajectories whose CoM leaves the stances' reach.
        start_moving: start with the plan's initial CoM velocity ``(xi_1 - x_s) / b`` (the
            torso moving, the contact limbs at rest); else start at rest.
        disturbance: a torso mass error and/or a push (:class:`~dcm_gym.sim.Disturbance`)
            that the controller does not know of.

    Returns:
        The :class:`RolloutRecord`.

    Raises:
        InvalidArgumentError: a trajectory that does not match the scenario or schedule, a
            stance contact the humanoid cannot hold, or bad settings.
        NonFiniteError: non-finite plan values.
    """
    if not isinstance(trajectory, Trajectory):
        raise InvalidArgumentError(
            f"trajectory: expected a dcm_gym.dcm.Trajectory, got {type(trajectory).__name__}"
        )
    for name in ("V", "xi_f", "x_s", "durations"):
        if not np.all(np.isfinite(getattr(trajectory, name))):
            raise NonFiniteError(f"trajectory.{name}: contains NaN or inf")
    hold = float(hold)
    if not np.isfinite(hold) or hold < 0.0:
        raise InvalidArgumentError(f"hold: must be a finite number >= 0, got {hold}")
    time_step = positive_scalar("time_step", time_step)
    if disturbance is not None and not isinstance(disturbance, Disturbance):
        raise InvalidArgumentError(
            f"disturbance: expected a dcm_gym.sim.Disturbance, got {type(disturbance).__name__}"
        )
    record_every = max(int(record_every), 1)
    robot = scenario.robot
    if abs(robot.b - trajectory.b) > 1e-9:
        raise InvalidArgumentError(
            f"trajectory: time constant b={trajectory.b:.4f} s does not match the scenario's "
            f"robot (b={robot.b:.4f} s)"
        )
    scenario_keys = {c.key for stance in scenario.stances for c in stance}
    segments = list(segments)
    for k, segment in enumerate(segments):
        try:
            stance = segment[2]
            contacts = list(stance)
        except (TypeError, IndexError):
            raise InvalidArgumentError(f"segments[{k}]: expected (start, end, Stance)") from None
        for contact in contacts:
            if contact.key not in scenario_keys:
                raise InvalidArgumentError(
                    f"segments[{k}]: contact {contact.name!r} is not a contact of scenario "
                    f"{scenario.name!r}"
                )
    x_start = as_float_array("trajectory.x_s", trajectory.com_waypoints[0], (3,))
    schedule = LimbSchedule(segments, x_start)
    if abs(schedule.duration - trajectory.duration) > 1e-6:
        raise InvalidArgumentError(
            f"segments: cover [0, {schedule.duration:g}] s but the trajectory lasts "
            f"{trajectory.duration:g} s"
        )
    if check_reach:
        _check_reach(trajectory, schedule, robot)

    rng = np.random.default_rng(seed)
    offset = rng.normal(0.0, float(initial_offset_std), 3) if initial_offset_std > 0 else 0.0
    spec = HumanoidSpec.for_scenario(scenario)

    sim = Simulation(time_step=time_step, gravity=robot.gravity)
    try:
        build_world(sim, scenario)
        humanoid = Humanoid(sim, spec)
        if disturbance is not None:
            disturbance.prepare(humanoid)
        _initial_pose(humanoid, schedule, x_start + offset)
        if start_moving:
            start = trajectory.sample([0.0])
            _initial_velocity(humanoid, schedule, start.com_velocity[0])
        feasibility = WrenchFeasibility(robot, regularization=1e-4)
        duration = trajectory.duration

        def com_reference(t: float) -> np.ndarray:
            return trajectory.sample([float(np.clip(t, 0.0, duration))]).com[0]

        planner = LimbPlanner(sim, humanoid, com_reference=com_reference)
        controller = WholeBodyController(humanoid, schedule, feasibility, gains, planner)
        return _run(
            sim,
            humanoid,
            controller,
            scenario,
            trajectory,
            schedule,
            hold,
            frame_fps,
            frame_size,
            record_every,
            max(int(control_every), 1),
            disturbance,
        )
    finally:
        sim.close()


def _run(
    sim,
    humanoid,
    controller,
    scenario,
    trajectory,
    schedule,
    hold,
    frame_fps,
    frame_size,
    every,
    control_every,
    disturbance,
):
    dt = sim.time_step
    robot = scenario.robot
    duration = trajectory.duration
    steps = int(round((duration + hold) / dt))
    times = np.arange(steps) * dt
    ref = trajectory.sample(np.minimum(times, duration))
    ref_com, ref_dcm = ref.com.copy(), ref.dcm.copy()
    xi_dot_ref = ref.dcm_velocity.copy()
    after = times > duration
    if np.any(after):
        # after the motion the DCM rests at its end point and the CoM converges to it, eq. (1)
        xi_end, x_end = ref.dcm[-1], ref.com[-1]
        decay = np.exp(-(times[after] - duration) / trajectory.b)[:, None]
        ref_dcm[after] = xi_end
        ref_com[after] = xi_end + (x_end - xi_end) * decay
        xi_dot_ref[after] = 0.0
    limbs = list(humanoid.limbs)
    body_names = {body: name for name, body in sim.bodies.items()}
    monitor = RolloutMonitor(
        humanoid, schedule, body_names, robot.delta_z, controller.gains.blend_time, duration
    )
    rec_t, rec_com, rec_ref, rec_dcm, rec_dref, rec_seg = [], [], [], [], [], []
    rec_fn = {limb: [] for limb in limbs}
    max_res = 0.0
    frames = []
    next_frame = 0.0
    camera_yaw = _camera_yaw(scenario, trajectory)
    wall0 = _time.perf_counter()
    cpu0 = _time.process_time()
    for i in range(steps):
        t = times[i]
        if i % control_every == 0 or i % every == 0 or frame_fps > 0:
            state = humanoid.read_state()
        if i % control_every == 0:
            out = controller.compute(t, state, ref_dcm[i], xi_dot_ref[i])
            max_res = max(max_res, out.residual_norm)
        else:  # PyBullet clears TORQUE_CONTROL forces after every step: hold them
            humanoid.apply_torques(out.torques)
        if disturbance is not None:
            disturbance.apply(humanoid, t)
        if i % every == 0:
            forces = monitor.observe(t, state, sim.contact_points(humanoid.body), ref_com[i])
            rec_t.append(t)
            rec_com.append(state.com)
            rec_ref.append(ref_com[i])
            rec_dcm.append(state.com + robot.b * state.com_velocity)
            rec_dref.append(ref_dcm[i])
            rec_seg.append(schedule.segment_index(t))
            for limb in limbs:
                rec_fn[limb].append(forces[limb])
        if frame_fps > 0 and t >= next_frame - 1e-12:
            frames.append(
                sim.render(
                    frame_size[0],
                    frame_size[1],
                    target=(float(state.com[0]), float(state.com[1]), 0.55),
                    yaw=camera_yaw,
                    pitch=-25.0,
                )
            )
            next_frame += 1.0 / frame_fps
        if monitor.fell:
            break
        sim.step()
    wall = _time.perf_counter() - wall0
    cpu = _time.process_time() - cpu0
    constraints = int(sim.physics.getNumConstraints())
    com = np.array(rec_com)
    com_ref = np.array(rec_ref)
    dcm = np.array(rec_dcm)
    dcm_ref = np.array(rec_dref)
    com_err = np.linalg.norm(com - com_ref, axis=1)
    dcm_err = np.linalg.norm(dcm - dcm_ref, axis=1)
    min_fn = monitor.min_normal_force
    min_fn = 0.0 if not np.isfinite(min_fn) else float(min_fn)
    com_max = float(com_err.max())
    failures = monitor.finish(np.array(rec_t), com_err)
    success = (
        (not monitor.fell)
        and com_max < SUCCESS_COM_ERROR
        and monitor.max_slip < SUCCESS_SLIP
        and monitor.max_unplanned < SUCCESS_UNPLANNED_FORCE
    )
    return RolloutRecord(
        scenario=str(getattr(scenario, "name", "")),
        time=np.array(rec_t),
        com=com,
        com_reference=com_ref,
        dcm=dcm,
        dcm_reference=dcm_ref,
        normal_forces={limb: np.array(v) for limb, v in rec_fn.items()},
        segment=np.array(rec_seg, dtype=int),
        com_error_rms=float(np.sqrt(np.mean(com_err**2))),
        com_error_max=com_max,
        dcm_error_rms=float(np.sqrt(np.mean(dcm_err**2))),
        dcm_error_max=float(dcm_err.max()),
        max_slip=float(monitor.max_slip),
        min_normal_force=min_fn,
        min_normal_force_ratio=min_fn / robot.weight,
        min_normal_force_contact=monitor.min_normal_force_contact,
        max_residual=float(max_res),
        max_unplanned_force=float(monitor.max_unplanned),
        fell=monitor.fell,
        fall_time=monitor.fall_time,
        success=bool(success),
        failures=failures,
        motion_duration=float(duration),
        simulated_seconds=float(len(rec_t) * every * dt),
        wall_seconds=float(wall),
        cpu_seconds=float(cpu),
        user_constraints=constraints,
        frames=frames,
        frame_fps=float(frame_fps),
    )


def rollout_plan(plan, scenario, **kwargs) -> RolloutRecord:
    """Simulate a :class:`~dcm_gym.planning.durations_plan.DurationPlan` (see :func:`simulate`)."""
    segments = segments_from_plan(plan)
    return simulate(scenario, plan.trajectory, segments, **kwargs)
