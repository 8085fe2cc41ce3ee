# Suite 'easy': held-out generator scenes with g(V_ini) > 0 that Nelder-Mead-200 solves (g_nm = 0).
# Chosen once by benchmarks/make_suites.py; 24 scenes, mean g_ini 1.426, mean g_nm 0.000 (Nelder-Mead, 200 iterations, from V_ini).
name: easy
scenes:
- generator: 1000100
  n: 9
  g_ini: 0.7995
  g_nm: 0.0
- generator: 1000101
  n: 9
  g_ini: 1.8333
  g_nm: 0.0
- generator: 1000102
  n: 9
  g_ini: 0.2026
  g_nm: 0.0
- generator: 1000103
  n: 9
  g_ini: 2.6167
  g_nm: 0.0
- generator: 1000104
  n: 9
  g_ini: 1.7055
  g_nm: 0.0
- generator: 1000106
  n: 9
  g_ini: 0.6465
  g_nm: 0.0
- generator: 1000107
  n: 9
  g_ini: 2.5646
  g_nm: 0.0
- generator: 1000109
  n: 9
  g_ini: 2.9422
  g_nm: 0.0
- generator: 1000113
  n: 9
  g_ini: 2.6692
  g_nm: 0.0
- generator: 1000114
  n: 9
  g_ini: 0.2554
  g_nm: 0.0
- generator: 1000116
  n: 9
  g_ini: 2.4812
  g_nm: 0.0
- generator: 1000117
  n: 9
  g_ini: 0.0173
  g_nm: 0.0
- generator: 1000118
  n: 9
  g_ini: 0.0424
  g_nm: 0.0
- generator: 1000120
  n: 9
  g_ini: 3.3361
  g_nm: 0.0
- generator: 1000122
  n: 9
  g_ini: 2.6904
  g_nm: 0.0
- generator: 1000123
  n: 9
  g_ini: 0.2342
  g_nm: 0.0
- generator: 1000124
  n: 9
  g_ini: 0.3289
  g_nm: 0.0
- generator: 1000125
  n: 9
  g_ini: 0.3409
  g_nm: 0.0
- generator: 1000126
  n: 9
  g_ini: 0.2983
  g_nm: 0.0
- generator: 1000128
  n: 9
  g_ini: 2.5702
  g_nm: 0.0
- generator: 1000129
  n: 9
  g_ini: 1.7969
  g_nm: 0.0
- generator: 1000132
  n: 9
  g_ini: 2.9422
  g_nm: 0.0
- generator: 1000133
  n: 9
  g_ini: 0.0451
  g_nm: 0.0
- generator: 1000135
  n: 9
  g_ini: 0.8685
  g_nm: 0.0
