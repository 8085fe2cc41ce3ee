# Suite 'hard': held-out family scenes with g(V_ini) > 0 where Nelder-Mead-200 leaves g_nm > 0.
# Chosen once by benchmarks/make_suites.py; 32 scenes, mean g_ini 2.279, mean g_nm 0.823 (Nelder-Mead, 200 iterations, from V_ini).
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
  g_ini: 1.4137
  g_nm: 0.4563
- family: stairs_down
  seed: 1001000
  n: 11
  g_ini: 3.4534
  g_nm: 1.0137
- family: table_hand
  seed: 1001000
  n: 9
  g_ini: 2.2194
  g_nm: 0.0075
- family: wall_hand
  seed: 1001000
  n: 12
  g_ini: 3.613
  g_nm: 2.4745
- family: two_hands
  seed: 1001000
  n: 12
  g_ini: 1.3241
  g_nm: 0.3326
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
- family: table_hand
  seed: 1001001
  n: 12
  g_ini: 3.7936
  g_nm: 2.1087
- family: two_hands
  seed: 1001001
  n: 12
  g_ini: 1.1027
  g_nm: 0.1706
- family: stepping_stones
  seed: 1001001
  n: 11
  g_ini: 2.9261
  g_nm: 2.0577
- family: turning_walk
  seed: 1001002
  n: 11
  g_ini: 1.6506
  g_nm: 0.5952
- family: stairs_up
  seed: 1001002
  n: 12
  g_ini: 0.6853
  g_nm: 0.0455
- family: stairs_down
  seed: 1001002
  n: 12
  g_ini: 4.0474
  g_nm: 0.8615
- family: ramp
  seed: 1001002
  n: 8
  g_ini: 1.2868
  g_nm: 0.1108
- family: table_hand
  seed: 1001002
  n: 12
  g_ini: 3.9852
  g_nm: 2.515
- family: wall_hand
  seed: 1001002
  n: 12
  g_ini: 3.7696
  g_nm: 2.3503
- family: two_hands
  seed: 1001002
  n: 12
  g_ini: 2.2807
  g_nm: 1.0977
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
  g_ini: 3.2194
  g_nm: 0.5881
- family: ramp
  seed: 1001003
  n: 11
  g_ini: 3.3195
  g_nm: 1.2916
- family: wall_hand
  seed: 1001003
  n: 12
  g_ini: 3.8923
  g_nm: 2.2656
- family: two_hands
  seed: 1001003
  n: 12
  g_ini: 1.2673
  g_nm: 0.1755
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
  g_ini: 3.8469
  g_nm: 0.7328
- family: wall_hand
  seed: 1001004
  n: 12
  g_ini: 3.9109
  g_nm: 2.1813
- family: two_hands
  seed: 1001004
  n: 12
  g_ini: 0.8689
  g_nm: 0.0694
