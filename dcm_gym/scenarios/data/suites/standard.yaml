# Suite 'standard': the first 4 held-out seeds of every scene family and the first 8 held-out generator seeds with g(V_ini) > 0.
# Chosen once by benchmarks/make_suites.py; 40 scenes, mean g_ini 1.955, mean g_nm 0.659 (Nelder-Mead, 200 iterations, from V_ini).
name: standard
scenes:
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
  g_ini: 3.0769
  g_nm: 0.3263
- family: ramp
  seed: 1000000
  n: 8
  g_ini: 1.0738
  g_nm: 0.0054
- family: table_hand
  seed: 1000000
  n: 12
  g_ini: 4.1615
  g_nm: 2.2056
- family: wall_hand
  seed: 1000000
  n: 12
  g_ini: 4.3178
  g_nm: 2.8344
- family: two_hands
  seed: 1000000
  n: 12
  g_ini: 1.7078
  g_nm: 0.5725
- family: stepping_stones
  seed: 1000000
  n: 8
  g_ini: 2.3027
  g_nm: 0.547
- family: turning_walk
  seed: 1000001
  n: 8
  g_ini: 0.2532
  g_nm: 0.0
- family: stairs_up
  seed: 1000001
  n: 12
  g_ini: 1.2906
  g_nm: 0.0557
- family: stairs_down
  seed: 1000001
  n: 8
  g_ini: 1.4983
  g_nm: 0.0312
- family: ramp
  seed: 1000001
  n: 11
  g_ini: 3.014
  g_nm: 2.4692
- family: table_hand
  seed: 1000001
  n: 9
  g_ini: 1.4695
  g_nm: 0.0
- family: wall_hand
  seed: 1000001
  n: 12
  g_ini: 4.028
  g_nm: 2.7014
- family: two_hands
  seed: 1000001
  n: 12
  g_ini: 1.4165
  g_nm: 0.4065
- family: stepping_stones
  seed: 1000001
  n: 11
  g_ini: 3.0002
  g_nm: 1.0018
- generator: 1005102
  n: 9
  g_ini: 1.3749
  g_nm: 0.0
- family: turning_walk
  seed: 1000002
  n: 11
  g_ini: 2.2533
  g_nm: 0.735
- family: stairs_up
  seed: 1000002
  n: 12
  g_ini: 0.987
  g_nm: 0.1215
- family: stairs_down
  seed: 1000002
  n: 11
  g_ini: 3.5191
  g_nm: 1.2087
- family: ramp
  seed: 1000002
  n: 8
  g_ini: 0.3191
  g_nm: 0.0
- family: table_hand
  seed: 1000002
  n: 12
  g_ini: 4.3595
  g_nm: 2.7056
- family: wall_hand
  seed: 1000002
  n: 9
  g_ini: 2.082
  g_nm: 0.0
- family: two_hands
  seed: 1000002
  n: 12
  g_ini: 0.9994
  g_nm: 0.1218
- family: stepping_stones
  seed: 1000002
  n: 11
  g_ini: 3.5545
  g_nm: 1.4034
- generator: 1005103
  n: 9
  g_ini: 0.256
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
  g_ini: 2.8137
  g_nm: 0.8714
- family: table_hand
  seed: 1000003
  n: 12
  g_ini: 4.0054
  g_nm: 2.2345
- family: wall_hand
  seed: 1000003
  n: 9
  g_ini: 0.3509
  g_nm: 0.0
- family: two_hands
  seed: 1000003
  n: 12
  g_ini: 1.7267
  g_nm: 0.7545
- family: stepping_stones
  seed: 1000003
  n: 11
  g_ini: 3.0116
  g_nm: 1.0056
- generator: 1005104
  n: 9
  g_ini: 1.3166
  g_nm: 0.0
- generator: 1005105
  n: 9
  g_ini: 0.5402
  g_nm: 0.0
- generator: 1005106
  n: 9
  g_ini: 0.3865
  g_nm: 0.0
- generator: 1005108
  n: 9
  g_ini: 0.4161
  g_nm: 0.0
- generator: 1005109
  n: 9
  g_ini: 0.6127
  g_nm: 0.0
- generator: 1005110
  n: 9
  g_ini: 1.9436
  g_nm: 0.0
