# Suite 'standard': the first 4 held-out seeds of every scene family and the first 8 held-out generator seeds with g(V_ini) > 0.
# Chosen once by benchmarks/make_suites.py; 40 scenes, mean g_ini 2.231, mean g_nm 0.658 (Nelder-Mead, 200 iterations, from V_ini).
name: standard
scenes:
- generator: 1005100
  n: 9
  g_ini: 0.8432
  g_nm: 0.0
- family: turning_walk
  seed: 1000000
  n: 11
  g_ini: 0.7631
  g_nm: 0.0658
- family: stairs_up
  seed: 1000000
  n: 8
  g_ini: 0.854
  g_nm: 0.0017
- family: stairs_down
  seed: 1000000
  n: 12
  g_ini: 2.9943
  g_nm: 0.4122
- family: ramp
  seed: 1000000
  n: 8
  g_ini: 1.3936
  g_nm: 0.0423
- family: table_hand
  seed: 1000000
  n: 12
  g_ini: 4.1481
  g_nm: 2.1561
- family: wall_hand
  seed: 1000000
  n: 12
  g_ini: 4.3347
  g_nm: 2.9372
- family: two_hands
  seed: 1000000
  n: 12
  g_ini: 1.8319
  g_nm: 0.6473
- family: stepping_stones
  seed: 1000000
  n: 8
  g_ini: 2.3077
  g_nm: 0.5807
- family: turning_walk
  seed: 1000001
  n: 8
  g_ini: 0.2532
  g_nm: 0.0
- family: stairs_up
  seed: 1000001
  n: 12
  g_ini: 1.057
  g_nm: 0.0706
- family: stairs_down
  seed: 1000001
  n: 8
  g_ini: 1.4983
  g_nm: 0.0312
- family: ramp
  seed: 1000001
  n: 11
  g_ini: 3.3335
  g_nm: 2.5935
- family: table_hand
  seed: 1000001
  n: 9
  g_ini: 1.4685
  g_nm: 0.0
- family: wall_hand
  seed: 1000001
  n: 12
  g_ini: 4.039
  g_nm: 2.6949
- family: two_hands
  seed: 1000001
  n: 12
  g_ini: 1.3961
  g_nm: 0.5004
- family: stepping_stones
  seed: 1000001
  n: 11
  g_ini: 3.0002
  g_nm: 1.0018
- generator: 1005102
  n: 9
  g_ini: 2.9774
  g_nm: 0.0
- family: turning_walk
  seed: 1000002
  n: 11
  g_ini: 2.2533
  g_nm: 0.735
- family: stairs_up
  seed: 1000002
  n: 12
  g_ini: 0.6823
  g_nm: 0.0384
- family: stairs_down
  seed: 1000002
  n: 11
  g_ini: 3.5191
  g_nm: 1.2087
- family: ramp
  seed: 1000002
  n: 8
  g_ini: 0.3275
  g_nm: 0.0
- family: table_hand
  seed: 1000002
  n: 12
  g_ini: 4.35
  g_nm: 2.6463
- family: wall_hand
  seed: 1000002
  n: 9
  g_ini: 2.179
  g_nm: 0.052
- family: two_hands
  seed: 1000002
  n: 12
  g_ini: 1.1732
  g_nm: 0.0578
- family: stepping_stones
  seed: 1000002
  n: 11
  g_ini: 3.5548
  g_nm: 1.283
- generator: 1005103
  n: 9
  g_ini: 2.5107
  g_nm: 0.0
- family: turning_walk
  seed: 1000003
  n: 11
  g_ini: 2.9718
  g_nm: 1.1503
- family: stairs_up
  seed: 1000003
  n: 11
  g_ini: 2.226
  g_nm: 0.6524
- family: stairs_down
  seed: 1000003
  n: 8
  g_ini: 1.9387
  g_nm: 0.1562
- family: ramp
  seed: 1000003
  n: 11
  g_ini: 2.8816
  g_nm: 0.8709
- family: table_hand
  seed: 1000003
  n: 12
  g_ini: 3.969
  g_nm: 2.0426
- family: wall_hand
  seed: 1000003
  n: 9
  g_ini: 0.4767
  g_nm: 0.0
- family: two_hands
  seed: 1000003
  n: 12
  g_ini: 1.7278
  g_nm: 0.6878
- family: stepping_stones
  seed: 1000003
  n: 11
  g_ini: 3.0116
  g_nm: 1.0056
- generator: 1005104
  n: 9
  g_ini: 3.0452
  g_nm: 0.0
- generator: 1005105
  n: 9
  g_ini: 1.1644
  g_nm: 0.0
- generator: 1005106
  n: 9
  g_ini: 1.9589
  g_nm: 0.0
- generator: 1005108
  n: 9
  g_ini: 2.6095
  g_nm: 0.0
- generator: 1005109
  n: 9
  g_ini: 2.2215
  g_nm: 0.0
