name: toro_paper
description: >
  The paper's Section VI case (Mesesan et al. 2018, Figs. 8-10) at the paper's difficulty:
  the geometry of toro_hemisphere unchanged (feet c1, c2 and c4 beyond the hemisphere, the
  left hand c3 on its support), with a TORO-like robot whose legs reach the CoM only between
  0.867 m and 0.91 m from a foot, whose hand reaches it between 0.15 m and 0.413 m from the
  support, and phases of 0.586-1.97 s. Chosen by benchmarks/tune_toro_paper.py, a seeded
  search over the feet's and the hand's reach limits, the duration bounds, the interpolation
  order and c4's position (about 1,300 scenes, each scored by the distance of Nelder-Mead-200
  from the rest VRPs to the paper's run, g(V_ini) = 0.50 and 0.42 after 200 iterations):
  here 0.543 and 0.395, where Nelder-Mead stops by its tolerances after 56 iterations
  (1,000 iterations give the same). Tight reach windows and a short t_max are what lower
  the rest plan's infeasible share of waypoint 6 (the step onto c4) below 0.587 and make
  Nelder-Mead stall; CMA-ES and margin descent reach g = 0.
robot:
  mass: 76.0
  delta_z: 0.9
  reach:
    foot: [0.867, 0.91]
    hand: [0.15, 0.413]
interpolation: 5
t_min: 0.586
t_max: 1.97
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
