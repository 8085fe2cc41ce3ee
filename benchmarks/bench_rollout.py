"""Rollout benchmark: simulated seconds per wall second of the PyBullet whole-body rollouts.

Run: .venv/bin/python benchmarks/bench_rollout.py
Prints a markdown section for benchmarks/RESULTS.md.

Reference, measured in the same run: stepping the same world (robot, obstacles) with zero joint
torques and no controller, i.e. the cost of PyBullet's physics alone at the same time step. The
ratio shows what the controller (state read-out, DCM law, piqp wrench QP (34), Jacobians) adds.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from dcm_gym import planning, scenarios
from dcm_gym.sim import Humanoid, HumanoidSpec, Simulation, build_world, rollout_plan
from dcm_gym.timing import plan_durations

SCENARIOS = ("flat_walk", "toro_hemisphere")


def bare_physics(scenario, seconds: float, time_step: float = 1e-3) -> tuple[float, float]:
    """Wall and CPU seconds of stepping the world with zero torques for ``seconds`` simulated."""
    sim = Simulation(time_step=time_step)
    try:
        build_world(sim, scenario)
        robot = scenario.robot
        humanoid = Humanoid(sim, HumanoidSpec.from_robot(robot.mass, robot.delta_z))
        spec = humanoid.spec
        humanoid.reset_configuration(
            [0.0, 0.0, spec.hip_height + spec.torso_offset], np.zeros(humanoid.n_joints)
        )
        steps = int(round(seconds / time_step))
        start, cpu = time.perf_counter(), time.process_time()
        for _ in range(steps):
            humanoid.apply_torques(np.zeros(humanoid.n_joints))
            sim.step()
        return time.perf_counter() - start, time.process_time() - cpu
    finally:
        sim.close()


def main() -> None:
    rows = []
    for name in SCENARIOS:
        scenario = scenarios.load(name)
        plan = plan_durations(planning.initial_waypoints(scenario), scenario)
        for control_every, label in ((2, "500 Hz (default)"), (1, "1 kHz")):
            record = rollout_plan(plan, scenario, hold=0.5, control_every=control_every)
            bare_wall, bare_cpu = bare_physics(scenario, record.simulated_seconds)
            rows.append(
                (
                    name,
                    label,
                    plan.planner_seconds,
                    record.motion_duration,
                    record.simulated_seconds,
                    record.wall_seconds,
                    record.real_time_factor,
                    record.simulated_seconds / record.cpu_seconds,
                    record.simulated_seconds / bare_cpu,
                    record.success,
                    record.com_error_max,
                )
            )
    print("## Duration planner and rollouts (`benchmarks/bench_rollout.py`)")
    print()
    print(
        f"Machine: {platform.machine()}, {os.cpu_count()} CPUs (shared), Python "
        f"{platform.python_version()}; PyBullet DIRECT, 1 ms physics step, no frames."
    )
    print()
    print(
        "| scenario | controller | planner s | motion s | simulated s | wall s "
        "| sim s / wall s | sim s / CPU s | bare physics sim s / CPU s | controller cost x "
        "| success | max CoM error cm |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, label, planner, motion, sim_s, wall, rtf, cpu_rtf, bare_rtf, ok, err in rows:
        print(
            f"| {name} | {label} | {planner:.2f} | {motion:.2f} | {sim_s:.2f} | {wall:.2f} "
            f"| {rtf:.2f} | {cpu_rtf:.2f} | {bare_rtf:.2f} | {bare_rtf / cpu_rtf:.1f} | {ok} "
            f"| {100 * err:.2f} |"
        )
    print()
    print(
        "Controller cost x: bare-physics speed divided by the rollout's speed (CPU time, both "
        "in this run). Wall time depends on the load of the shared machine. The paper reports a "
        "3.8 s motion planned in 1.7 s (Matlab) for toro_hemisphere."
    )


if __name__ == "__main__":
    main()
