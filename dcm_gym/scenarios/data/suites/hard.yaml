# Suite 'hard': held-out family scenes with g(V_ini) > 0 where Nelder-Mead-200 leaves g_nm > 0.
# Chosen once by benchmarks/make_suites.py; 32 scenes, mean g_ini 2.231, mean g_nm 0.818 (Nelder-Mead, 200 iterations, from V_ini).
name: hard
scenes:
- family: turning_walk
  seed: 1001000
  n: 8
  g_ini: 0.4464
  g_nm: 0.0027
- family: stairs_up
  seed: 1001000
  n: 12
  g_ini: 1.1806
  g_nm: 0.2929
- family: stairs_down
  seed: 1001000
  n: 11
  g_ini: 3.4534
  g_nm: 1.0137
- family: wall_hand
  seed: 1001000
  n: 12
  g_ini: 3.6155
  g_nm: 2.5782
- family: two_hands
  seed: 1001000
  n: 12
  g_ini: 1.3293
  g_nm: 0.397
- family: stepping_stones
  seed: 1001000
  n: 11
  g_ini: 2.8648
  g_nm: 1.0764
- family: turning_walk
  seed: 1001001
  n: 8
  g_ini: 1.3001
  g_nm: 0.1551
- family: stairs_up
  seed: 1001001
  n: 11
  g_ini: 1.5358
  g_nm: 0.3667
- family: stairs_down
  seed: 1001001
  n: 8
  g_ini: 1.9526
  g_nm: 0.1864
- family: ramp
  seed: 1001001
  n: 8
  g_ini: 0.3541
  g_nm: 0.0132
- family: table_hand
  seed: 1001001
  n: 12
  g_ini: 3.8038
  g_nm: 1.6566
- family: two_hands
  seed: 1001001
  n: 12
  g_ini: 1.1551
  g_nm: 0.2663
- family: stepping_stones
  seed: 1001001
  n: 11
  g_ini: 2.9261
  g_nm: 1.4199
- family: turning_walk
  seed: 1001002
  n: 11
  g_ini: 1.6506
  g_nm: 0.5952
- family: stairs_up
  seed: 1001002
  n: 12
  g_ini: 0.7378
  g_nm: 0.0538
- family: stairs_down
  seed: 1001002
  n: 12
  g_ini: 4.0149
  g_nm: 0.996
- family: ramp
  seed: 1001002
  n: 8
  g_ini: 1.6025
  g_nm: 0.3533
- family: table_hand
  seed: 1001002
  n: 12
  g_ini: 3.9718
  g_nm: 2.4887
- family: wall_hand
  seed: 1001002
  n: 12
  g_ini: 3.7724
  g_nm: 2.3521
- family: two_hands
  seed: 1001002
  n: 12
  g_ini: 2.3331
  g_nm: 1.1834
- family: stepping_stones
  seed: 1001002
  n: 8
  g_ini: 1.5764
  g_nm: 0.2546
- family: turning_walk
  seed: 1001003
  n: 8
  g_ini: 1.1419
  g_nm: 0.123
- family: stairs_down
  seed: 1001003
  n: 12
  g_ini: 3.1
  g_nm: 0.7025
- family: ramp
  seed: 1001003
  n: 11
  g_ini: 3.3903
  g_nm: 1.2991
- family: wall_hand
  seed: 1001003
  n: 12
  g_ini: 3.8971
  g_nm: 2.3376
- family: two_hands
  seed: 1001003
  n: 12
  g_ini: 1.2868
  g_nm: 0.297
- family: stepping_stones
  seed: 1001003
  n: 8
  g_ini: 0.9227
  g_nm: 0.0474
- family: turning_walk
  seed: 1001004
  n: 8
  g_ini: 1.8547
  g_nm: 0.2027
- family: stairs_up
  seed: 1001004
  n: 11
  g_ini: 1.4504
  g_nm: 0.4182
- family: stairs_down
  seed: 1001004
  n: 12
  g_ini: 3.8285
  g_nm: 0.6855
- family: wall_hand
  seed: 1001004
  n: 12
  g_ini: 3.9158
  g_nm: 2.2045
- family: two_hands
  seed: 1001004
  n: 12
  g_ini: 1.0169
  g_nm: 0.1674
