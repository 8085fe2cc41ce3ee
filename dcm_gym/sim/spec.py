"""The humanoid's body: its geometry and masses (:class:`HumanoidSpec`) and its URDF.

The robot is a floating torso (the base link, most of the mass) with four identical 6-DoF limb
chains: two legs ending in box feet and two arms ending in box hands. Each chain is a spherical
proximal joint (yaw z, roll x, pitch y), a telescopic prismatic joint along the limb (-z of the
upper segment) and a 2-DoF distal joint (pitch y, roll x) carrying the end box. Every link
collides with the world, with full-size geometry: the torso's inertial box, capsules over the
whole limb segments (the lower one is the telescope's inner tube, long enough to cover the
segment at every extension in the joint limits), a sphere at each wrist and ankle, the end
boxes, a sphere for the head; so every contact force comes from PyBullet's contact physics,
planned (end boxes on their contacts) or not (a shin on a step edge), on a body no thinner than
the robot. The robot does not collide with itself. Total mass and standing CoM height match the
scenario's :class:`RobotModel`.

:meth:`HumanoidSpec.to_urdf` writes the URDF (inertias given explicitly) that
:class:`~dcm_gym.sim.humanoid.Humanoid` loads. Pure data and text: no pybullet here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.errors import InvalidArgumentError

__all__ = ["LimbSpec", "HumanoidSpec", "LIMB_NAMES", "JOINT_AXES", "TUBE_OVERLAP"]

#: Limb names in build order.
LIMB_NAMES = ("right_leg", "left_leg", "right_arm", "left_arm")

#: Joint axes of a limb chain in its child link frames, in chain order.
JOINT_AXES = (
    np.array([0.0, 0.0, 1.0]),  # proximal yaw
    np.array([1.0, 0.0, 0.0]),  # proximal roll
    np.array([0.0, 1.0, 0.0]),  # proximal pitch
    np.array([0.0, 0.0, -1.0]),  # telescopic extension
    np.array([0.0, 1.0, 0.0]),  # distal pitch
    np.array([1.0, 0.0, 0.0]),  # distal roll
)
_JOINT_SUFFIX = ("yaw", "roll", "pitch", "extend", "distal_pitch", "distal_roll")


@dataclass(frozen=True)
class LimbSpec:
    """Geometry and masses of one 6-DoF limb chain.

    Attributes:
        name: limb name (one of :data:`LIMB_NAMES`).
        kind: contact kind of its end box, ``"foot"`` or ``"hand"``.
        attach: proximal joint position in the torso frame (relative to the torso CoM), m.
        upper_length: proximal joint to the telescopic joint's origin, m.
        lower_length: telescopic origin to the distal joint at zero extension, m.
        extension_range: telescopic joint limits ``(lower, upper)``, m.
        end_height: distal joint height above the end box's contact face, m.
        end_half_extents: end box half extents ``(hx, hy, hz)``, m.
        masses: link masses (yaw link, roll link, upper, lower, distal-pitch link, end box), kg.
        torque_limits: joint effort limits, N m for revolute joints and N for the telescopic one.
    """

    name: str
    kind: str
    attach: tuple[float, float, float]
    upper_length: float
    lower_length: float
    extension_range: tuple[float, float]
    end_height: float
    end_half_extents: tuple[float, float, float]
    masses: tuple[float, ...]
    torque_limits: tuple[float, ...]

    @property
    def mass(self) -> float:
        """Total limb mass in kg."""
        return float(sum(self.masses))

    @property
    def nominal_length(self) -> float:
        """Proximal-to-distal joint distance at zero extension, m."""
        return self.upper_length + self.lower_length

    @property
    def segment_radii(self) -> tuple[float, float]:
        """Radii (m) of the upper and lower segments (visual cylinders and collision capsules)."""
        radius = 0.05 if self.kind == "foot" else 0.035
        return radius, 0.8 * radius

    @property
    def inner_tube_length(self) -> float:
        """Length (m) of the lower segment's collision capsule axis (the telescope's inner tube).

        It runs from the distal joint up past the telescopic joint's origin by the largest
        extension (plus :data:`TUBE_OVERLAP`), so that at full extension it still reaches into
        the upper segment's capsule: the two capsules cover the proximal-to-distal segment at
        every extension within the joint limits.
        """
        return self.lower_length + self.extension_range[1] + TUBE_OVERLAP

    @property
    def wrist_gap(self) -> float:
        """Distance (m) from the distal joint to the end box's far face from the contact."""
        return self.end_height - 2.0 * self.end_half_extents[2]


@dataclass(frozen=True)
class HumanoidSpec:
    """The whole robot: torso box and the four limbs, sized from a robot model.

    Use :meth:`from_robot` to match a scenario's mass and CoM height.

    Attributes:
        mass: total mass in kg.
        com_height: standing CoM height above the soles, m (the robot's Delta z).
        torso_mass: base link mass in kg.
        torso_half_extents: torso box half extents in m.
        hip_height: standing hip (leg proximal joint) height above the soles, m.
        limbs: the four :class:`LimbSpec` in :data:`LIMB_NAMES` order.
    """

    mass: float
    com_height: float
    torso_mass: float
    torso_half_extents: tuple[float, float, float]
    hip_height: float
    limbs: tuple[LimbSpec, ...] = field(default_factory=tuple)

    @classmethod
    def from_robot(
        cls,
        mass: float = 76.0,
        com_height: float = 0.9,
        foot_half_extents=(0.11, 0.05),
        hand_half_extents=(0.05, 0.04),
    ) -> HumanoidSpec:
        """Size the humanoid for a robot model of given mass (kg) and CoM height (m).

        The torso's attachment height is solved so that the whole-body CoM of the standing pose
        (legs vertical, arms hanging) is ``com_height`` above the soles.
        """
        mass = positive_scalar("mass", mass)
        com_height = positive_scalar("com_height", com_height)
        if not 0.6 <= com_height <= 1.3:
            raise InvalidArgumentError(
                f"com_height: the humanoid is built for 0.6 m .. 1.3 m, got {com_height}"
            )
        foot = as_float_array("foot_half_extents", foot_half_extents, (2,))
        hand = as_float_array("hand_half_extents", hand_half_extents, (2,))
        scale = mass / 76.0
        hip_height = com_height - 0.08
        ankle = 0.07
        leg_length = hip_height - ankle
        leg_masses = tuple(scale * m for m in (0.2, 0.2, 1.6, 1.0, 0.1, 0.8))
        arm_masses = tuple(scale * m for m in (0.2, 0.2, 1.0, 0.8, 0.1, 0.4))
        leg_limits = (250.0, 400.0, 400.0, 2500.0, 300.0, 200.0)
        arm_limits = (100.0, 150.0, 150.0, 1200.0, 100.0, 100.0)
        torso_mass = mass - 2.0 * sum(leg_masses) - 2.0 * sum(arm_masses)
        torso_half = (0.12, 0.17, 0.25)
        # Whole-body CoM height of the standing pose as a function of the torso offset h above
        # the hips; solve the linear equation for h.
        upper, lower = 0.40 * leg_length, 0.60 * leg_length
        leg_z = np.array(
            [
                hip_height,
                hip_height,
                hip_height - 0.5 * upper,
                hip_height - upper - 0.5 * lower,
                ankle,
                ankle - 0.5 * (ankle + 0.03),
            ]
        )
        leg_moment = 2.0 * float(np.dot(leg_masses, leg_z))
        # the arm is a telescope that retracts to 8 cm between shoulder and wrist: its upper
        # segment (the outer tube) is 10 cm, so that the upper capsule stays behind the wrist
        # at the shortest arm lengths a hand on a wall or rail takes (about 13 cm)
        arm_upper, arm_lower, wrist = 0.10, 0.26, 0.06
        shoulder_offset = 0.20  # shoulder above the torso CoM
        arm_rel = np.array(
            [
                0.0,
                0.0,
                -0.5 * arm_upper,
                -arm_upper - 0.5 * arm_lower,
                -arm_upper - arm_lower,
                -arm_upper - arm_lower - wrist * 0.6,
            ]
        )
        arm_mass = 2.0 * sum(arm_masses)
        arm_moment_rel = 2.0 * float(np.dot(arm_masses, arm_rel + shoulder_offset))
        # mass * com = torso*(hip + h) + legs + arms*(hip + h) + arm_rel
        offset = (mass * com_height - leg_moment - arm_moment_rel) / (
            torso_mass + arm_mass
        ) - hip_height
        limbs = []
        for name in LIMB_NAMES:
            side = -1.0 if name.startswith("right") else 1.0
            if name.endswith("leg"):
                limbs.append(
                    LimbSpec(
                        name=name,
                        kind="foot",
                        attach=(0.0, 0.1 * side, -offset),
                        upper_length=upper,
                        lower_length=lower,
                        extension_range=(-0.5 * leg_length, 0.25 * leg_length),
                        end_height=ankle,
                        end_half_extents=(float(foot[0]), float(foot[1]), 0.02),
                        masses=leg_masses,
                        torque_limits=leg_limits,
                    )
                )
            else:
                limbs.append(
                    LimbSpec(
                        name=name,
                        kind="hand",
                        attach=(0.0, (torso_half[1] + 0.06) * side, shoulder_offset),
                        upper_length=arm_upper,
                        lower_length=arm_lower,
                        extension_range=(-0.28, 0.4),
                        end_height=wrist,
                        end_half_extents=(float(hand[0]), float(hand[1]), 0.015),
                        masses=arm_masses,
                        torque_limits=arm_limits,
                    )
                )
        return cls(
            mass=mass,
            com_height=com_height,
            torso_mass=torso_mass,
            torso_half_extents=torso_half,
            hip_height=hip_height,
            limbs=tuple(limbs),
        )

    @classmethod
    def for_scenario(cls, scenario) -> HumanoidSpec:
        """The humanoid the rollouts build for a scenario.

        Its robot's mass and CoM height; feet and hands of the scenario's first rectangular
        foot and hand contacts (else 0.22 x 0.10 m and 0.10 x 0.08 m).
        """
        contacts = [c for stance in scenario.stances for c in stance if not c.is_point]
        hand = next((c.half_extents for c in contacts if c.kind == "hand"), (0.05, 0.04))
        foot = next((c.half_extents for c in contacts if c.kind == "foot"), (0.11, 0.05))
        robot = scenario.robot
        return cls.from_robot(robot.mass, robot.delta_z, foot, hand)

    @property
    def torso_offset(self) -> float:
        """Torso CoM height above the hips in the standing pose, m."""
        return -self.limbs[0].attach[2]

    def torso_boxes(self) -> list[tuple[tuple[float, ...], tuple[float, ...]]]:
        """``(centre, half extents)`` of the torso's collision boxes in its frame, m.

        One box: the torso's inertial box (:attr:`torso_half_extents`, centred on the torso
        CoM), so that the body that collides is the body whose inertia is simulated, not a
        slimmer one. The planner's torso clearance (:mod:`dcm_gym.sim.clearance`) checks the
        same boxes.
        """
        return [((0.0, 0.0, 0.0), tuple(float(v) for v in self.torso_half_extents))]

    def head_sphere(self) -> tuple[tuple[float, float, float], float]:
        """``(centre, radius)`` of the head sphere in the torso frame (on top of the box), m."""
        radius = 0.09
        return (0.0, 0.0, self.torso_half_extents[2] + radius), radius

    def to_urdf(self) -> str:
        """The URDF text of the robot (inertias given explicitly)."""
        parts = ['<?xml version="1.0"?>', '<robot name="dcm_gym_humanoid">']
        tx, ty, tz = self.torso_half_extents
        parts.append(
            _link(
                "torso",
                self.torso_mass,
                _box_inertia(self.torso_mass, tx, ty, tz),
                visuals=[_box_xml(c, h, "0.35 0.45 0.7 1") for c, h in self.torso_boxes()]
                + [_sphere_xml(*self.head_sphere(), "0.9 0.8 0.7 1")],
                collisions=[_box_xml(c, h, "", collision=True) for c, h in self.torso_boxes()]
                + [_sphere_collision(*self.head_sphere())],
            )
        )
        for limb in self.limbs:
            parts.extend(_limb_xml(limb))
        parts.append("</robot>")
        return "\n".join(parts)


#: Rotational inertia (kg m^2) of the small links between the axes of a spherical joint. Large
#: enough that motion along a gimbal singularity (two axes aligned) stays well damped at 1 kHz.
_JOINT_LINK_INERTIA = 0.005


#: Overlap (m) of the lower segment's capsule axis with the upper one's at full extension.
TUBE_OVERLAP = 0.01


def _box_inertia(m: float, hx: float, hy: float, hz: float) -> tuple[float, float, float]:
    return (
        m * (hy**2 + hz**2) / 3.0,
        m * (hx**2 + hz**2) / 3.0,
        m * (hx**2 + hy**2) / 3.0,
    )


def _rod_inertia(m: float, length: float, radius: float) -> tuple[float, float, float]:
    side = m * (3 * radius**2 + length**2) / 12.0
    return (side, side, 0.5 * m * radius**2)


def _fmt(values) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def _material(rgba: str) -> str:
    """A material element named after its colour (URDF materials are shared by name)."""
    name = "rgba_" + rgba.replace(" ", "_").replace(".", "p")
    return f'<material name="{name}"><color rgba="{rgba}"/></material>'


def _box_xml(origin, half, rgba, collision: bool = False) -> str:
    tag = "collision" if collision else "visual"
    size = _fmt(2.0 * np.asarray(half, dtype=float))
    material = "" if collision else _material(rgba)
    return (
        f'<{tag}><origin xyz="{_fmt(origin)}"/><geometry><box size="{size}"/></geometry>'
        f"{material}</{tag}>"
    )


def _sphere_xml(origin, radius, rgba) -> str:
    return (
        f'<visual><origin xyz="{_fmt(origin)}"/><geometry><sphere radius="{radius:.6g}"/>'
        f"</geometry>{_material(rgba)}</visual>"
    )


def _capsule_collision(origin, length, radius) -> str:
    """A capsule collision shape along the link's z axis (cylinder length plus two caps)."""
    return (
        f'<collision><origin xyz="{_fmt(origin)}"/><geometry><capsule length="{length:.6g}" '
        f'radius="{radius:.6g}"/></geometry></collision>'
    )


def _sphere_collision(origin, radius) -> str:
    return (
        f'<collision><origin xyz="{_fmt(origin)}"/><geometry><sphere radius="{radius:.6g}"/>'
        "</geometry></collision>"
    )


def _cylinder_xml(origin, length, radius, rgba) -> str:
    return (
        f'<visual><origin xyz="{_fmt(origin)}"/><geometry><cylinder length="{length:.6g}" '
        f'radius="{radius:.6g}"/></geometry>{_material(rgba)}</visual>'
    )


def _link(name, mass, inertia, com=(0.0, 0.0, 0.0), visuals=(), collisions=()) -> str:
    ixx, iyy, izz = inertia
    body = "".join(visuals) + "".join(collisions)
    return (
        f'<link name="{name}"><inertial><origin xyz="{_fmt(com)}"/><mass value="{mass:.6g}"/>'
        f'<inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" iyz="0"/>'
        f"</inertial>{body}</link>"
    )


def _joint(name, kind, parent, child, origin, axis, lower, upper, effort) -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{_fmt(origin)}"/><axis xyz="{_fmt(axis)}"/>'
        f'<limit lower="{lower:.6g}" upper="{upper:.6g}" effort="{effort:.6g}" velocity="50"/>'
        f'<dynamics damping="0" friction="0"/></joint>'
    )


def _limb_xml(limb: LimbSpec) -> list[str]:
    colour = "0.25 0.25 0.3 1" if limb.kind == "foot" else "0.3 0.35 0.45 1"
    end_colour = "0.9 0.5 0.1 1" if limb.kind == "foot" else "0.9 0.75 0.2 1"
    upper_radius, lower_radius = limb.segment_radii
    names = [f"{limb.name}_{s}" for s in _JOINT_SUFFIX]
    origins = [
        limb.attach,
        (0, 0, 0),
        (0, 0, 0),
        (0, 0, -limb.upper_length),
        (0, 0, -limb.lower_length),
        (0, 0, 0),
    ]
    if limb.kind == "foot":
        revolute = [(-0.8, 0.8), (-0.7, 0.7), (-1.6, 1.6), None, (-1.2, 1.2), (-0.8, 0.8)]
    else:
        # the distal pitch turns +-2.9 rad: a hand flat on a wall that the torso walks past
        # needs more than +-2.4 (random-1005105 and wall_hand-1000002 ran it into its limit,
        # tilted the plate onto one edge and slipped); a roll range as wide lets the start
        # pick a wrist branch that runs into its limits later (random-1780029 slipped)
        revolute = [(-1.5, 1.5), (-2.2, 2.2), (-2.6, 2.6), None, (-2.9, 2.9), (-2.2, 2.2)]
    m = limb.masses
    hx, hy, hz = limb.end_half_extents
    # floor on the end box inertia: keeps the distal joints well conditioned at a 1 kHz step
    floor = 0.01 if limb.kind == "foot" else 0.005
    box_centre = (0.0, 0.0, -(limb.end_height - hz))
    # collision capsules over the whole segment (no self-collision, so they may overlap each
    # other and the torso): the upper one from the proximal joint to the telescopic joint's
    # origin; the lower one (the telescope's inner tube) from the distal joint up past that
    # origin by the largest extension, so that no extension opens a gap; a sphere on the end
    # link covers the distal joint to the end box (the wrist or ankle) at every distal angle
    tube = limb.inner_tube_length
    tube_centre = (0.0, 0.0, 0.5 * tube - limb.lower_length)
    links = [
        _link(names[0] + "_link", m[0], (_JOINT_LINK_INERTIA,) * 3),
        _link(names[1] + "_link", m[1], (_JOINT_LINK_INERTIA,) * 3),
        _link(
            names[2] + "_link",
            m[2],
            _rod_inertia(m[2], limb.upper_length, upper_radius),
            com=(0, 0, -0.5 * limb.upper_length),
            visuals=[
                _cylinder_xml(
                    (0, 0, -0.5 * limb.upper_length), limb.upper_length, upper_radius, colour
                )
            ],
            collisions=[
                _capsule_collision(
                    (0, 0, -0.5 * limb.upper_length), limb.upper_length, upper_radius
                )
            ],
        ),
        _link(
            names[3] + "_link",
            m[3],
            _rod_inertia(m[3], limb.lower_length, lower_radius),
            com=(0, 0, -0.5 * limb.lower_length),
            visuals=[_cylinder_xml(tube_centre, tube, lower_radius, colour)],
            collisions=[_capsule_collision(tube_centre, tube, lower_radius)],
        ),
        _link(names[4] + "_link", m[4], (_JOINT_LINK_INERTIA,) * 3),
        _link(
            names[5] + "_link",
            m[5],
            tuple(max(v, floor) for v in _box_inertia(m[5], hx, hy, hz)),
            com=box_centre,
            visuals=[_box_xml(box_centre, (hx, hy, hz), end_colour)],
            collisions=[_box_xml(box_centre, (hx, hy, hz), end_colour, collision=True)]
            + ([_sphere_collision((0, 0, 0), limb.wrist_gap)] if limb.wrist_gap > 0.0 else []),
        ),
    ]
    out = []
    parent = "torso"
    for k in range(6):
        child = names[k] + "_link"
        if k == 3:
            lo, hi = limb.extension_range
            kind = "prismatic"
        else:
            lo, hi = revolute[k]
            kind = "revolute"
        out.append(
            _joint(
                names[k],
                kind,
                parent,
                child,
                origins[k],
                JOINT_AXES[k],
                lo,
                hi,
                limb.torque_limits[k],
            )
        )
        out.append(links[k])
        parent = child
    return out
