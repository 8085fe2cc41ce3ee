"""PyBullet's measured friction ratio of one limb's end box during a rollout (a test spy)."""

from __future__ import annotations

import numpy as np

from dcm_gym.sim import controller as controller_module


def record_friction_ratios(monkeypatch, limb: str, min_normal: float) -> list[float]:
    """Spy on every control step: |tangential| / normal force of the limb's end box.

    The forces are PyBullet's contact points (normal force and both lateral friction forces),
    summed over the end box, recorded while the total normal force exceeds ``min_normal`` (N).
    Returns the list the rollout fills.
    """
    ratios: list[float] = []
    compute = controller_module.WholeBodyController.compute

    def spy(self, t, state, xi_ref, xi_dot_ref):
        hum = self.humanoid
        link = hum.end_link[limb]
        points = [c for c in hum.sim.contact_points(hum.body) if c[3] == link]
        normal = sum(c[9] for c in points)
        if normal > min_normal:
            tangential = sum(c[10] * np.asarray(c[11]) + c[12] * np.asarray(c[13]) for c in points)
            ratios.append(float(np.linalg.norm(tangential)) / normal)
        return compute(self, t, state, xi_ref, xi_dot_ref)

    monkeypatch.setattr(controller_module.WholeBodyController, "compute", spy)
    return ratios
