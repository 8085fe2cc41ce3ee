name: toro_paper
description: >
  The paper's Section VI case (Mesesan et al. 2018, Figs. 8-10) at the paper's difficulty:
  the geometry of toro_hemisphere (feet c1, c2, c4 around the hemisphere, the left hand c3 on
  its support), with a TORO-like robot whose legs reach the CoM only between 0.91 m and
  0.95 m from a foot (no crouch, no stretch) and phases of 0.45-10 s. Chosen by
  benchmarks/tune_toro_paper.py: of 200+ grid points over the feet's and the hand's reach
  limits, friction, the duration bounds and the interpolation order, this one comes closest to
  the paper's Nelder-Mead run (g(V_ini) = 0.50, 0.42 after 200 iterations): here 0.59 and
  0.34. g(V_ini) never fell below 0.587 on the grid where Nelder-Mead-200 also stalls above 0
  (the step onto c4, waypoint 6, keeps a fixed share of its hull out of reach).
robot:
  mass: 76.0
  delta_z: 0.9
  reach:
    foot: [0.91, 0.95]
    hand: [0.15, 0.7]
interpolation: 5
t_min: 0.45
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
