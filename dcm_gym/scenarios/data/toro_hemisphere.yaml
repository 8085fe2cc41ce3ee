name: toro_hemisphere
description: >
  The paper's Section VI case (Mesesan et al. 2018, Figs. 8-10): a TORO-like humanoid
  (76 kg, CoM 0.9 m above the feet) leans on a horizontal support with its left hand
  (c3) while stepping with the right foot (c1 -> c4) over a large hemispherical obstacle.
  Four stances, seven VRP waypoints mapped [0, 0, 1, 1, 2, 3, 3].
robot:
  mass: 76.0
  delta_z: 0.9
  reach:
    foot: [0.6, 1.04]
    hand: [0.15, 0.7]
interpolation: 5
t_min: 0.1
t_max: 10.0
contacts:
  c1: {kind: foot, position: [0.0, -0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  c2: {kind: foot, position: [0.0, 0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  c3: {kind: hand, position: [0.25, 0.4, 0.9], normal: [0, 0, 1], half_extents: [0.05, 0.04], friction: 0.7}
  c4: {kind: foot, position: [0.62, -0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
stances:
  - [c1, c2]
  - [c1, c2, c3]
  - [c2, c3]
  - [c2, c3, c4]
waypoint_stances: [0, 0, 1, 1, 2, 3, 3]
obstacles:
  - {type: hemisphere, center: [0.33, -0.1, 0.0], radius: 0.15}
  - {type: box, center: [0.25, 0.4, 0.85], half_extents: [0.15, 0.06, 0.05]}
