name: wall_support
description: >
  Side-stepping along a wall: the right hand (h1) pushes on a vertical wall (normal along +y)
  while the right foot steps forward, then the left foot follows. The hand force is horizontal
  and its vertical share is limited by friction. Seven stances, nine VRP waypoints.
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
  h1: {kind: hand, position: [0.35, -0.5, 1.1], normal: [0, 1, 0], half_extents: [0.05, 0.04], friction: 0.7}
  r1: {kind: foot, position: [0.65, -0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
  l1: {kind: foot, position: [0.65, 0.1, 0.0], normal: [0, 0, 1], half_extents: [0.11, 0.05], friction: 0.7}
stances:
  - [l0, r0]
  - [l0, r0, h1]
  - [l0, h1]
  - [l0, h1, r1]
  - [h1, r1]
  - [h1, r1, l1]
  - [r1, l1]
waypoint_stances: [0, 0, 1, 2, 3, 4, 5, 6, 6]
obstacles:
  - {type: box, center: [0.3, -0.55, 0.9], half_extents: [0.8, 0.05, 0.9]}
