"""PyBullet simulation: a simple multi-body humanoid, a whole-body controller and rollouts.

This is the only subpackage of dcm_gym that imports pybullet (install the ``sim`` extra).

Public names: :class:`Simulation` (the simulator wrapper), :class:`Humanoid` and
:class:`HumanoidSpec` (the robot), :class:`WholeBodyController` and :class:`ControllerGains`
(the tracker), :class:`LimbPlanner` and :class:`LimbPath` (collision-free limb paths),
:class:`LimbSchedule`, :func:`simulate`, :func:`rollout_plan`, :class:`RolloutRecord` and
:class:`RolloutMonitor` with its :class:`FailureEvent` causes, :class:`Disturbance` (mass
errors, pushes, friction factors, start offsets) and :func:`disturbances`, the named
disturbance protocols (:data:`PROTOCOLS`), :func:`world_solids` and :class:`TorsoClearance`
(the world and the torso's clearance from it, :class:`BodyAwareFeasibility` for the duration
planner), :func:`torso_aware_waypoints` with :class:`TorsoAwareMargins` (waypoints moved until
the torso clears the world at g = 0), and :func:`rollout_waypoints`, the verdict on a VRP
placement (:class:`RolloutVerdict`).
"""

from __future__ import annotations

from dcm_gym.sim.body_placement import TorsoAwareMargins, torso_aware_waypoints
from dcm_gym.sim.clearance import BodyAwareFeasibility, TorsoClearance, torso_clearance
from dcm_gym.sim.client import Simulation
from dcm_gym.sim.controller import ControllerGains, ControlOutput, WholeBodyController
from dcm_gym.sim.disturbance import Disturbance
from dcm_gym.sim.executability import (
    RolloutVerdict,
    plan_for_rollout,
    plan_verdict,
    rollout_waypoints,
    simulate_verdict,
)
from dcm_gym.sim.humanoid import Humanoid, HumanoidState
from dcm_gym.sim.limbs import LimbPath, LimbPlanner
from dcm_gym.sim.monitor import FailureEvent, RolloutMonitor
from dcm_gym.sim.protocols import PROTOCOLS, disturbances
from dcm_gym.sim.record import RolloutRecord
from dcm_gym.sim.rollout import rollout_plan, segments_from_plan, simulate
from dcm_gym.sim.schedule import LimbSchedule, schedule_from_switch_times
from dcm_gym.sim.spec import HumanoidSpec, LimbSpec
from dcm_gym.sim.world import Solid, build_world, ground_height, surface_frictions, world_solids

__all__ = [
    "TorsoAwareMargins",
    "torso_aware_waypoints",
    "BodyAwareFeasibility",
    "Solid",
    "TorsoClearance",
    "plan_for_rollout",
    "torso_clearance",
    "world_solids",
    "ControlOutput",
    "ControllerGains",
    "Disturbance",
    "PROTOCOLS",
    "disturbances",
    "plan_verdict",
    "simulate_verdict",
    "FailureEvent",
    "LimbPath",
    "LimbPlanner",
    "RolloutMonitor",
    "RolloutVerdict",
    "rollout_waypoints",
    "surface_frictions",
    "Humanoid",
    "HumanoidSpec",
    "HumanoidState",
    "LimbSchedule",
    "LimbSpec",
    "RolloutRecord",
    "Simulation",
    "WholeBodyController",
    "build_world",
    "ground_height",
    "rollout_plan",
    "schedule_from_switch_times",
    "segments_from_plan",
    "simulate",
]
