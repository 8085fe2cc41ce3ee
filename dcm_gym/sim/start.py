"""The start state of a rollout: the humanoid placed on its first stance, then set moving.

:func:`initial_pose` puts the contact limbs of the first schedule segment on their contacts
with the CoM at the plan's start point (by IK of each limb) and lets the free limbs that make
a contact later hover above it (:data:`HOVER_HEIGHT`) when they can reach there;
:func:`initial_velocity` gives the torso the plan's start CoM velocity with the contact limbs
at rest. These are the only state resets of a rollout, before its first step.
"""

from __future__ import annotations

import numpy as np

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.sim.humanoid import Humanoid, rotation_error
from dcm_gym.sim.schedule import LimbSchedule

__all__ = ["HOVER_HEIGHT", "initial_pose", "initial_velocity"]

#: Height above its first contact at which a free limb starts when it can reach there, m.
HOVER_HEIGHT = 0.08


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


def initial_pose(humanoid: Humanoid, schedule: LimbSchedule, x_start: np.ndarray) -> None:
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


def initial_velocity(humanoid: Humanoid, schedule: LimbSchedule, velocity: np.ndarray) -> None:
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
