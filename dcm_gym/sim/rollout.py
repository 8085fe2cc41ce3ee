"""Roll a planned DCM/CoM motion out in PyBullet and record how well it was tracked.

:func:`simulate` builds the world of a scenario (ground, obstacles as static bodies, supports
under raised contacts, each surface with its scenario friction, :mod:`dcm_gym.sim.world`),
places the humanoid on the first stance with its CoM at the plan's start point (the only pose
reset, before the first step, :mod:`dcm_gym.sim.start`), then orchestrates: the
:class:`~dcm_gym.sim.controller.WholeBodyController` tracks at every control step, its
:class:`~dcm_gym.sim.limbs.LimbPlanner` plans the swings, the
:class:`~dcm_gym.sim.monitor.RolloutMonitor` judges and the
:class:`~dcm_gym.sim.record.RolloutRecorder` keeps the samples. It returns a
:class:`~dcm_gym.sim.record.RolloutRecord`: CoM and DCM tracking errors, contact slip, the
minimum measured normal force of the contacts that should be loaded, unplanned contact on any
link, fall detection, a success flag, the failure events with their causes and optional frames.
:func:`rollout_plan` does the same for a :class:`~dcm_gym.planning.durations_plan.DurationPlan`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.dcm import Trajectory
from dcm_gym.errors import InvalidArgumentError, NonFiniteError
from dcm_gym.sim.client import Simulation
from dcm_gym.sim.controller import ControllerGains, WholeBodyController
from dcm_gym.sim.disturbance import Disturbance
from dcm_gym.sim.humanoid import Humanoid
from dcm_gym.sim.limbs import LimbPlanner
from dcm_gym.sim.monitor import RolloutMonitor
from dcm_gym.sim.record import RolloutRecord, RolloutRecorder
from dcm_gym.sim.schedule import LimbSchedule
from dcm_gym.sim.spec import HumanoidSpec
from dcm_gym.sim.start import initial_pose, initial_velocity
from dcm_gym.sim.world import build_world

__all__ = ["LoopSettings", "simulate", "rollout_plan", "segments_from_plan"]


@dataclass(frozen=True)
class LoopSettings:
    """What the control loop of one rollout runs (validated by :func:`simulate`).

    Attributes:
        scenario: the scenario (its ``name``, ``robot`` and ``obstacles`` are used).
        trajectory: the planned DCM/CoM trajectory.
        schedule: the limb schedule of the plan's segments.
        hold: extra simulated time after the motion, holding the final reference, s.
        record_every: record every k-th physics step (k >= 1).
        control_every: run the controller every k-th physics step (k >= 1).
        frame_fps: frames rendered per simulated second (0: none).
        frame_size: ``(width, height)`` of rendered frames, pixels.
        disturbance: the disturbance acting on the robot, if any, with its push window in
            rollout time (:meth:`~dcm_gym.sim.disturbance.Disturbance.for_motion`).
    """

    scenario: object
    trajectory: Trajectory
    schedule: LimbSchedule
    hold: float
    record_every: int
    control_every: int
    frame_fps: float
    frame_size: tuple[int, int]
    disturbance: Disturbance | None


def segments_from_plan(plan) -> list:
    """``(start, end, stance)`` segments of a DurationPlan's contact schedule."""
    try:
        schedule = plan.contact_schedule
    except AttributeError:
        raise InvalidArgumentError(
            f"plan: expected a DurationPlan with a contact_schedule, got {type(plan).__name__}"
        ) from None
    return [(s.start, s.end, s.stance) for s in schedule]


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
        disturbance: a torso mass error, a push, a world friction factor and/or an initial
            CoM offset (:class:`~dcm_gym.sim.Disturbance`, e.g. a case of
            :func:`dcm_gym.sim.disturbances`) that the controller does not know of; the
            offset adds to the seeded one.

    Returns:
        The :class:`~dcm_gym.sim.record.RolloutRecord`.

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

    settings = LoopSettings(
        scenario=scenario,
        trajectory=trajectory,
        schedule=schedule,
        hold=hold,
        record_every=record_every,
        control_every=max(int(control_every), 1),
        frame_fps=frame_fps,
        frame_size=frame_size,
        disturbance=None if disturbance is None else disturbance.for_motion(trajectory.duration),
    )
    rng = np.random.default_rng(seed)
    offset = rng.normal(0.0, float(initial_offset_std), 3) if initial_offset_std > 0 else 0.0
    if disturbance is not None:
        offset = offset + np.asarray(disturbance.initial_com_offset)
    spec = HumanoidSpec.for_scenario(scenario)

    sim = Simulation(time_step=time_step, gravity=robot.gravity)
    try:
        friction_scale = 1.0 if disturbance is None else disturbance.friction_scale
        build_world(sim, scenario, friction_scale=friction_scale)
        humanoid = Humanoid(sim, spec)
        if disturbance is not None:
            disturbance.prepare(humanoid)
        initial_pose(humanoid, schedule, x_start + offset)
        if start_moving:
            start = trajectory.sample([0.0])
            initial_velocity(humanoid, schedule, start.com_velocity[0])
        feasibility = WrenchFeasibility(robot, regularization=1e-4)
        duration = trajectory.duration

        def com_reference(t: float) -> np.ndarray:
            return trajectory.sample([float(np.clip(t, 0.0, duration))]).com[0]

        planner = LimbPlanner(sim, humanoid, com_reference=com_reference)
        controller = WholeBodyController(humanoid, schedule, feasibility, gains, planner)
        return _run(sim, humanoid, controller, settings)
    finally:
        sim.close()


def _references(trajectory: Trajectory, times: np.ndarray):
    """Planned CoM, DCM and DCM velocity at the loop's times (held at rest after the motion)."""
    duration = trajectory.duration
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
    return ref_com, ref_dcm, xi_dot_ref


def _run(
    sim: Simulation,
    humanoid: Humanoid,
    controller: WholeBodyController,
    settings: LoopSettings,
) -> RolloutRecord:
    """The control loop: track, disturb, observe and record until the end or a fall."""
    dt = sim.time_step
    scenario, trajectory, schedule = settings.scenario, settings.trajectory, settings.schedule
    every, control_every = settings.record_every, settings.control_every
    frame_fps, frame_size = settings.frame_fps, settings.frame_size
    disturbance = settings.disturbance
    robot = scenario.robot
    duration = trajectory.duration
    steps = int(round((duration + settings.hold) / dt))
    times = np.arange(steps) * dt
    ref_com, ref_dcm, xi_dot_ref = _references(trajectory, times)
    body_names = {body: name for name, body in sim.bodies.items()}
    monitor = RolloutMonitor(
        humanoid,
        schedule,
        body_names,
        robot.delta_z,
        controller.gains.blend_time,
        duration,
        phase_starts=trajectory.phase_start_times,
    )
    recorder = RolloutRecorder(list(humanoid.limbs), robot.b, every, dt, frame_fps)
    camera_yaw = _camera_yaw(scenario, trajectory)
    recorder.start()
    for i in range(steps):
        t = times[i]
        if i % control_every == 0 or i % every == 0 or frame_fps > 0:
            state = humanoid.read_state()
        if i % control_every == 0:
            out = controller.compute(t, state, ref_dcm[i], xi_dot_ref[i])
            recorder.add_residual(out.residual_norm)
        else:  # PyBullet clears TORQUE_CONTROL forces after every step: hold them
            humanoid.apply_torques(out.torques)
        if disturbance is not None and disturbance.apply(humanoid, t):
            recorder.add_push(disturbance.push)
        if i % every == 0:
            forces = monitor.observe(t, state, sim.contact_points(humanoid.body), ref_com[i])
            recorder.add_sample(t, state, ref_com[i], ref_dcm[i], schedule.segment_index(t), forces)
        if recorder.frame_due(t):
            recorder.add_frame(
                sim.render(
                    frame_size[0],
                    frame_size[1],
                    target=(float(state.com[0]), float(state.com[1]), 0.55),
                    yaw=camera_yaw,
                    pitch=-25.0,
                )
            )
        if monitor.fell:
            break
        sim.step()
    recorder.stop()
    return recorder.record(
        scenario=str(getattr(scenario, "name", "")),
        monitor=monitor,
        weight=robot.weight,
        duration=duration,
        user_constraints=int(sim.physics.getNumConstraints()),
        disturbance=None if disturbance is None else disturbance.to_dict(),
    )


def rollout_plan(plan, scenario, **kwargs) -> RolloutRecord:
    """Simulate a :class:`~dcm_gym.planning.durations_plan.DurationPlan` (see :func:`simulate`)."""
    segments = segments_from_plan(plan)
    return simulate(scenario, plan.trajectory, segments, **kwargs)
