name: stairs_up
description: >
  Climbing three stairs of 15 cm rise and 30 cm run (right foot on step 1, left on step 2,
  right on step 3, closing left step), alternating double and single support. Nine stances,
  eleven VRP waypoints. The non-coplanar double-support stances make dynamics bind.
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
  l0: {kind: foot, position: [0.0, 0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  r0: {kind: foot, position: [0.0, -0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  r1: {kind: foot, position: [0.3, -0.1, 0.15], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  l2: {kind: foot, position: [0.6, 0.1, 0.3], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  r3: {kind: foot, position: [0.9, -0.1, 0.45], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  l3: {kind: foot, position: [0.9, 0.1, 0.45], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
stances:
  - [l0, r0]
  - [l0]
  - [l0, r1]
  - [r1]
  - [r1, l2]
  - [l2]
  - [l2, r3]
  - [r3]
  - [r3, l3]
waypoint_stances: [0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 8]
obstacles:
  - {type: box, center: [0.3, 0.0, 0.075], half_extents: [0.15, 0.4, 0.075]}
  - {type: box, center: [0.6, 0.0, 0.15], half_extents: [0.15, 0.4, 0.15]}
  - {type: box, center: [0.9, 0.0, 0.225], half_extents: [0.15, 0.4, 0.225]}
