name: flat_walk
description: >
  Four steps of 35 cm on flat ground (right, left, right, closing left step), alternating
  double and single support. Nine stances, eleven VRP waypoints. On flat ground with coplanar
  VRPs the cost is driven by kinematic reach and single-support polygons (see NOTES.md).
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
  r1: {kind: foot, position: [0.35, -0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  l1: {kind: foot, position: [0.7, 0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  r2: {kind: foot, position: [1.05, -0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  l2: {kind: foot, position: [1.05, 0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
stances:
  - [l0, r0]
  - [l0]
  - [l0, r1]
  - [r1]
  - [r1, l1]
  - [l1]
  - [l1, r2]
  - [r2]
  - [r2, l2]
waypoint_stances: [0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 8]
obstacles: []
