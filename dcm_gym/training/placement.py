"""The learned policy's placement methods of :func:`dcm_gym.planning.place`.

Importing this module registers ``policy``, ``policy+nm`` and ``policy+descent``
(:func:`dcm_gym.planning.place` imports it on first use of one of them, so that planning
itself never imports torch). Each takes ``policy``: a :class:`TrainedPolicy`, a policy folder,
or None for the shipped policy (loaded once per process).
"""

from __future__ import annotations

import time
from pathlib import Path

from dcm_gym._validation import short
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning.placement import Placement, register_method, result

__all__ = ["policy_placement"]

_LOADED: dict[str | None, object] = {}


def _policy(policy):
    """A TrainedPolicy for ``policy`` (itself, a folder, or None: the shipped one)."""
    from dcm_gym.training.policy import TrainedPolicy, load_policy, load_shipped_policy

    if isinstance(policy, TrainedPolicy):
        return policy
    key = None if policy is None else str(Path(policy))
    if key not in _LOADED:
        _LOADED[key] = load_shipped_policy() if key is None else load_policy(key)
    return _LOADED[key]


def policy_placement(scene, *, policy=None, check: bool = True, nearest: bool = True) -> Placement:
    """The policy's one-step proposal on a prepared scene (see :meth:`TrainedPolicy.place`)."""
    trained = _policy(policy)
    if trained.max_episode_steps != 1:
        placed = trained.place(scene.scenario, check=check, nearest=nearest)
    else:
        placed = trained.propose(scene, check=check, nearest=nearest)
    return result(
        scene,
        placed.V,
        placed.cost,
        evaluations=placed.evaluations,
        seconds=placed.seconds,
        method="policy",
        step=float(placed.step),
        proposal_g=float(placed.final_cost),
        proposal_certified=bool(placed.certified),
        initial_g=float(placed.initial_cost),
    )


def _proposal_details(placed: Placement) -> dict:
    """What a refinement keeps of the policy's placement: its g and its proposal's step s."""
    details = {"policy_g": placed.g}
    for key in ("step", "proposal_certified"):
        if key in placed.details:
            details[key] = placed.details[key]
    return details


def _start(scene, start, policy) -> Placement:
    if start is None:
        return policy_placement(scene, policy=policy)
    if not isinstance(start, Placement) or start.method != "policy":
        raise InvalidArgumentError(
            f"start: expected the Placement of method 'policy' to refine, got {short(start)}"
        )
    return start


def _policy_nm(scene, *, policy=None, refine_iterations: int = 30, start=None) -> Placement:
    """The policy, then ``refine_iterations`` of Nelder-Mead on g from its V (none at g = 0)."""
    from dcm_gym.planning.optimize import nelder_mead

    placed = _start(scene, start, policy)
    began = time.perf_counter()
    V, g, evaluations = placed.V, placed.g, 0
    if int(refine_iterations) > 0 and placed.g > 0.0:  # g = 0 is optimal
        refined = nelder_mead(
            scene.scenario,
            V0=placed.V,
            max_iterations=int(refine_iterations),
            cost_model=scene.cost_model,
        )
        if float(refined.cost) < placed.g:
            V, g = refined.V, float(refined.cost)
        evaluations = int(refined.evaluations)
    return result(
        scene,
        V,
        g,
        evaluations=placed.evaluations + evaluations,
        seconds=placed.seconds + time.perf_counter() - began,
        method="policy+nm",
        **_proposal_details(placed),
    )


def _policy_descent(
    scene, *, policy=None, max_iterations: int = 10, region: float = 0.3, start=None
) -> Placement:
    """The policy, then :func:`margin_descent` from its V when it is not certified.

    The box stays ``V_ini +- region`` (the policy's own), so the refinement moves inside the
    same region as every other method. From the policy's V, 10 trust-region steps certify
    every suite scene that 30 do (the same mean g on ``standard`` and ``hard``, at 0.6 of
    the time); the scenes left uncertified spent the other 20 steps without lowering g.
    """
    from dcm_gym.planning.descent import margin_descent

    placed = _start(scene, start, policy)
    began = time.perf_counter()
    V, g, evaluations = placed.V, placed.g, 0
    if not placed.certified and int(max_iterations) > 0:
        found = margin_descent(
            scene.scenario,
            scene.rest,
            start=placed.V,
            region=region,
            max_iterations=int(max_iterations),
            cost_model=scene.cost_model,
        )
        evaluations = int(found.evaluations)
        if found.cost < g:
            V, g = found.V, float(found.cost)
    return result(
        scene,
        V,
        g,
        evaluations=placed.evaluations + evaluations,
        seconds=placed.seconds + time.perf_counter() - began,
        method="policy+descent",
        **_proposal_details(placed),
    )


register_method("policy", policy_placement)
register_method("policy+nm", _policy_nm)
register_method("policy+descent", _policy_descent)
