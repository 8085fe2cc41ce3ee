"""Test helpers shared by several test files: scenes changed in one respect, build counters."""

from __future__ import annotations

from dcm_gym.contacts import Contact, Stance
from dcm_gym.scenarios.scenario import Scenario


def with_frictions(scenario, foot: float, hand: float, suffix: str = "-frictions"):
    """The scenario with every foot contact at friction ``foot`` and every hand at ``hand``.

    Returns ``(scenario, contacts)``: the new scenario and its contacts by name.
    """
    contacts = {}
    for stance in scenario.stances:
        for c in stance:
            contacts.setdefault(
                c.name,
                Contact(
                    c.position,
                    c.rotation,
                    half_extents=c.half_extents,
                    friction=foot if c.kind == "foot" else hand,
                    max_normal_force=c.max_normal_force,
                    name=c.name,
                    kind=c.kind,
                ),
            )
    changed = Scenario(
        name=scenario.name + suffix,
        stances=[Stance([contacts[c.name] for c in stance]) for stance in scenario.stances],
        waypoint_stances=scenario.waypoint_stances,
        robot=scenario.robot,
        interpolation=scenario.interpolation,
        t_min=scenario.t_min,
        t_max=scenario.t_max,
        obstacles=scenario.obstacles,
    )
    return changed, contacts


def count_builds():
    """Count rest-VRP solves and WrenchPolytope constructions in this process.

    Returns ``(counts, undo)``: the live counters ``{"rest": n, "polytope": m}`` and the
    function that puts the real ones back (a worker process has no monkeypatch).
    """
    import dcm_gym.contacts.polytope as polytope
    import dcm_gym.planning.rest as rest

    counts = {"rest": 0, "polytope": 0}
    real_solve, real_init = rest.solve_rest_vrps, polytope.WrenchPolytope.__init__

    def solve(*args, **kwargs):
        counts["rest"] += 1
        return real_solve(*args, **kwargs)

    def init(self, *args, **kwargs):
        counts["polytope"] += 1
        real_init(self, *args, **kwargs)

    def undo():
        rest.solve_rest_vrps, polytope.WrenchPolytope.__init__ = real_solve, real_init

    rest.solve_rest_vrps, polytope.WrenchPolytope.__init__ = solve, init
    return counts, undo
