"""Fixed-shape observation of the VRP placement environment.

Every scenario of a family maps to the same flat float32 vector: waypoints and contacts are
padded to ``max_waypoints`` and ``max_contacts`` slots with masks, positions are expressed
relative to the waypoints (so the observation is invariant to horizontal translations of the
whole scene) and every entry is clipped into finite bounds.

Layout (``G`` global entries, then ``max_waypoints`` blocks of ``W`` entries each):

* global (``G = 2``): ``g(V) / max_waypoints`` in [0, 1] and ``n / max_waypoints`` in [0, 1];
* per waypoint slot ``i`` (``W = 5 + 9 * max_contacts``):

  - ``mask``: 1 for a real waypoint, 0 for padding;
  - ``displacement`` (3): ``(v_i - r_i) / region_half_extents`` in [-1, 1], with ``r_i`` the
    rest VRP of the waypoint's stance (36);
  - ``feasible_fraction``: ``#F_i / #Q_i`` of (38), in [0, 1];
  - per contact slot ``j`` of the waypoint's stance (9 entries): ``mask``, ``is_hand``,
    ``is_surface`` (each 0 or 1), ``(p_j - v_i) / position_scale`` (3, clipped to
    [-position_bound, position_bound]) with ``p_j`` the contact position in the world frame,
    and the contact normal (3, world frame) in [-1, 1].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError, ShapeError

__all__ = ["ObservationLayout", "StanceGeometry", "build_observation", "stance_geometry"]

GLOBAL_SIZE = 2
WAYPOINT_HEAD = 5
CONTACT_SIZE = 9


@dataclass(frozen=True)
class StanceGeometry:
    """Padded contact geometry of the stance of every waypoint slot.

    Attributes:
        positions: (max_waypoints, max_contacts, 3) contact positions in the world frame, m.
        normals: (max_waypoints, max_contacts, 3) unit surface normals in the world frame.
        flags: (max_waypoints, max_contacts, 3) ``[mask, is_hand, is_surface]`` as 0/1.
        waypoint_mask: (max_waypoints,) 1 for real waypoints, 0 for padding.
    """

    positions: np.ndarray
    normals: np.ndarray
    flags: np.ndarray
    waypoint_mask: np.ndarray


@dataclass(frozen=True)
class ObservationLayout:
    """Sizes and bounds of the padded observation vector.

    Attributes:
        max_waypoints: number of waypoint slots (scenarios with more waypoints are rejected).
        max_contacts: number of contact slots per stance.
        position_scale: length dividing the contact positions relative to the waypoints, in m.
        position_bound: clip bound of the scaled relative positions (dimensionless).
    """

    max_waypoints: int
    max_contacts: int
    position_scale: float = 1.0
    position_bound: float = 5.0

    @property
    def waypoint_size(self) -> int:
        """Entries per waypoint slot."""
        return WAYPOINT_HEAD + CONTACT_SIZE * self.max_contacts

    @property
    def size(self) -> int:
        """Length of the flat observation vector."""
        return GLOBAL_SIZE + self.max_waypoints * self.waypoint_size

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the (low, high) float32 bounds of the observation vector."""
        low = np.zeros(self.size, dtype=np.float32)
        high = np.ones(self.size, dtype=np.float32)
        block_low = low[GLOBAL_SIZE:].reshape(self.max_waypoints, self.waypoint_size)
        block_high = high[GLOBAL_SIZE:].reshape(self.max_waypoints, self.waypoint_size)
        block_low[:, 1:4] = -1.0
        contacts_low = block_low[:, WAYPOINT_HEAD:].reshape(
            self.max_waypoints, self.max_contacts, CONTACT_SIZE
        )
        contacts_high = block_high[:, WAYPOINT_HEAD:].reshape(
            self.max_waypoints, self.max_contacts, CONTACT_SIZE
        )
        contacts_low[:, :, 3:6] = -self.position_bound
        contacts_high[:, :, 3:6] = self.position_bound
        contacts_low[:, :, 6:9] = -1.0
        return low, high

    def space(self) -> spaces.Box:
        """The observation space: a finite float32 Box."""
        low, high = self.bounds()
        return spaces.Box(low=low, high=high, dtype=np.float32)

    def build(
        self,
        geometry: StanceGeometry,
        V: np.ndarray,
        displacement: np.ndarray,
        feasible_fractions: np.ndarray,
        cost: float,
    ) -> np.ndarray:
        """Assemble the observation of the current waypoints.

        Args:
            geometry: padded stance geometry of the scenario.
            V: (n, 3) current VRP waypoints in the world frame, m.
            displacement: (n, 3) ``(v_i - r_i) / region_half_extents``.
            feasible_fractions: (n,) per-waypoint feasible fractions of (38).
            cost: g(V) of (38).

        Returns:
            The float32 observation vector, inside :meth:`space`.
        """
        return self.fill(
            self.template(geometry, V.shape[0]), geometry, V, displacement, feasible_fractions, cost
        )

    def template(self, geometry: StanceGeometry, n: int) -> np.ndarray:
        """The entries of a scene's observations that do not depend on V (read-only).

        The waypoint count and masks and the contact flags and normals; :meth:`fill` completes
        a copy. Build it once per scene (the environment keeps one per prepared scene).

        Args:
            geometry: padded stance geometry of the scenario.
            n: the scenario's number of waypoints.
        """
        obs = np.zeros(self.size, dtype=np.float32)
        obs[1] = n / self.max_waypoints
        blocks = obs[GLOBAL_SIZE:].reshape(self.max_waypoints, self.waypoint_size)
        blocks[:n, 0] = 1.0
        contacts = blocks[:, WAYPOINT_HEAD:].reshape(
            self.max_waypoints, self.max_contacts, CONTACT_SIZE
        )
        contacts[:, :, 0:3] = geometry.flags
        contacts[:, :, 6:9] = geometry.normals
        low, high = self._cached_bounds()
        np.clip(obs, low, high, out=obs)
        obs.setflags(write=False)
        return obs

    def fill(
        self,
        template: np.ndarray,
        geometry: StanceGeometry,
        V: np.ndarray,
        displacement: np.ndarray,
        feasible_fractions: np.ndarray,
        cost: float,
    ) -> np.ndarray:
        """The observation: a copy of :meth:`template` with the entries that depend on V.

        Args and result as :meth:`build`, with the scene's ``template``.
        """
        n = V.shape[0]
        obs = template.copy()
        obs[0] = cost / self.max_waypoints
        blocks = obs[GLOBAL_SIZE:].reshape(self.max_waypoints, self.waypoint_size)
        blocks[:n, 1:4] = displacement
        blocks[:n, 4] = feasible_fractions
        contacts = blocks[:n, WAYPOINT_HEAD:].reshape(n, self.max_contacts, CONTACT_SIZE)
        relative = (geometry.positions[:n] - V[:, None, :]) / self.position_scale
        relative *= geometry.flags[:n, :, 0:1]
        contacts[:, :, 3:6] = relative
        low, high = self._cached_bounds()
        np.clip(obs, low, high, out=obs)
        return obs

    def mirror_y(self, observations: np.ndarray) -> np.ndarray:
        """Observations of the scenes mirrored in the x-z plane (``y -> -y``), (..., size).

        The problem is symmetric under that reflection (gravity along z, reach by distance,
        symmetric friction cones and support rectangles), so a mirrored observation is the
        observation of the mirrored scene: the y entries of the displacements, relative contact
        positions and normals change sign; masks, flags, fractions and g do not.
        """
        mirrored = np.array(observations, dtype=np.float32, copy=True)
        blocks = mirrored[..., GLOBAL_SIZE:].reshape(
            mirrored.shape[:-1] + (self.max_waypoints, self.waypoint_size)
        )
        blocks[..., 2] *= -1.0  # displacement y
        contacts = blocks[..., WAYPOINT_HEAD:].reshape(
            blocks.shape[:-1] + (self.max_contacts, CONTACT_SIZE)
        )
        contacts[..., 4] *= -1.0  # relative position y
        contacts[..., 7] *= -1.0  # normal y
        return mirrored

    def _cached_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        cached = self.__dict__.get("_bounds")
        if cached is None:
            cached = self.bounds()
            object.__setattr__(self, "_bounds", cached)
        return cached


def stance_geometry(scenario, layout: ObservationLayout) -> StanceGeometry:
    """Pad the contact geometry of every waypoint's stance into fixed-shape arrays.

    Args:
        scenario: a :class:`dcm_gym.scenarios.Scenario` (stances, waypoint-to-stance map).
        layout: observation layout giving the slot counts.

    Returns:
        The padded :class:`StanceGeometry`.

    Raises:
        InvalidArgumentError: the scenario has more waypoints or contacts per stance than the
            layout's slots.
    """
    stance_of = np.asarray(scenario.waypoint_stances, dtype=int)
    n = stance_of.shape[0]
    if n > layout.max_waypoints:
        raise InvalidArgumentError(
            f"scenario {scenario.name!r}: {n} waypoints exceed max_waypoints="
            f"{layout.max_waypoints}; construct the environment with a larger max_waypoints"
        )
    shape = (layout.max_waypoints, layout.max_contacts, 3)
    positions = np.zeros(shape)
    normals = np.zeros(shape)
    flags = np.zeros(shape, dtype=np.float32)
    for i, stance_index in enumerate(stance_of):
        contacts = list(scenario.stances[int(stance_index)].contacts)
        if len(contacts) > layout.max_contacts:
            raise InvalidArgumentError(
                f"scenario {scenario.name!r}: stance {int(stance_index)} has {len(contacts)} "
                f"contacts, more than max_contacts={layout.max_contacts}"
            )
        for j, contact in enumerate(contacts):
            positions[i, j] = np.asarray(contact.position, dtype=float)
            normals[i, j] = np.asarray(contact.normal, dtype=float)
            flags[i, j, 0] = 1.0
            flags[i, j, 1] = 1.0 if getattr(contact, "kind", "foot") == "hand" else 0.0
            flags[i, j, 2] = 0.0 if getattr(contact, "half_extents", None) is None else 1.0
    waypoint_mask = np.zeros(layout.max_waypoints, dtype=np.float32)
    waypoint_mask[:n] = 1.0
    return StanceGeometry(
        positions=positions,
        normals=normals.astype(np.float32),
        flags=flags,
        waypoint_mask=waypoint_mask,
    )


def build_observation(
    scene,
    V,
    layout: ObservationLayout | None = None,
    region_half_extents: float | Sequence[float] = 0.3,
    *,
    geometry: StanceGeometry | None = None,
    cost: float | None = None,
    feasible_fractions: np.ndarray | None = None,
) -> np.ndarray:
    """The VRP placement environment's observation of waypoints ``V`` in a scene.

    This is the function :class:`dcm_gym.envs.VrpPlacementEnv` builds its observations with,
    so a policy can observe any ``V`` without an environment: the observation of
    ``env.reset(options={"scenario": s, "V": V})`` equals
    ``build_observation(s, V, env.unwrapped.layout, env.unwrapped.region_half_extents)``.

    Args:
        scene: a :class:`dcm_gym.envs.sources.PreparedScenario` (``env.unwrapped.prepared_scenario``
            or :func:`dcm_gym.envs.prepare_scenario`), or a scenario name, YAML path or Scenario
            (prepared through the same cache).
        V: (n, 3) VRP waypoints in the world frame, m.
        layout: slot counts and position scaling; default ``ObservationLayout(12, 4)``, the
            environment's defaults.
        region_half_extents: half extents of the box around each rest VRP, m (scalar or (3,)),
            as the environment argument; the displacement entries are divided by it.
        geometry: ``stance_geometry(scene.scenario, layout)`` when already at hand.
        cost: g(V) of (38) when already computed (with ``feasible_fractions``); by default
            g is evaluated with the scene's cost model (its cached value at the rest VRPs).
        feasible_fractions: (n,) per-waypoint feasible fractions of (38), with ``cost``.

    Returns:
        The float32 observation vector, inside ``layout.space()``.

    Raises:
        ShapeError, NonFiniteError: ``V`` is not a finite (n, 3) array.
        InvalidArgumentError: only one of ``cost`` and ``feasible_fractions`` given, or the
            scene does not fit the layout.
        OutOfRangeError: a non-positive ``region_half_extents``.
    """
    from dcm_gym.envs.sources import prepare_scenario

    scene = prepare_scenario(scene)
    layout = ObservationLayout(max_waypoints=12, max_contacts=4) if layout is None else layout
    rest = scene.rest
    V = as_float_array("V", V, rest.shape)
    half = as_float_array("region_half_extents", region_half_extents)
    if half.shape not in ((), (3,)):
        raise ShapeError(
            f"region_half_extents: expected a scalar or shape (3,), got shape {half.shape}"
        )
    if np.any(half <= 0.0):
        raise OutOfRangeError(f"region_half_extents: every entry must be > 0 m, got {half}")
    if geometry is None:
        geometry = stance_geometry(scene.scenario, layout)
    if (cost is None) != (feasible_fractions is None):
        raise InvalidArgumentError("cost, feasible_fractions: give both or neither")
    if cost is None:
        if np.array_equal(V, rest):
            cost, feasible_fractions = scene.start_cost, scene.start_fractions
        else:
            breakdown = scene.cost_model.evaluate(V)
            cost, feasible_fractions = float(breakdown.cost), breakdown.feasible_fractions
    fractions = np.asarray(feasible_fractions, dtype=float)
    displacement = (V - rest) / half
    return layout.build(geometry, V, displacement, fractions, float(cost))
