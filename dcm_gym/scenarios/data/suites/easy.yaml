# Suite 'easy': held-out generator scenes with g(V_ini) > 0 that Nelder-Mead-200 solves (g_nm = 0).
# Chosen once by benchmarks/make_suites.py; 24 scenes, mean g_ini 0.811, mean g_nm 0.000 (Nelder-Mead, 200 iterations, from V_ini).
name: easy
scenes:
- generator: 1000100
  n: 9
  g_ini: 0.1046
  g_nm: 0.0
- generator: 1000101
  n: 9
  g_ini: 0.3855
  g_nm: 0.0
- generator: 1000103
  n: 9
  g_ini: 0.2888
  g_nm: 0.0
- generator: 1000104
  n: 9
  g_ini: 0.3097
  g_nm: 0.0
- generator: 1000106
  n: 9
  g_ini: 0.0702
  g_nm: 0.0
- generator: 1000107
  n: 9
  g_ini: 0.4
  g_nm: 0.0
- generator: 1000109
  n: 9
  g_ini: 0.9587
  g_nm: 0.0
- generator: 1000110
  n: 9
  g_ini: 1.3232
  g_nm: 0.0
- generator: 1000111
  n: 9
  g_ini: 1.1367
  g_nm: 0.0
- generator: 1000113
  n: 9
  g_ini: 0.6137
  g_nm: 0.0
- generator: 1000116
  n: 9
  g_ini: 0.6589
  g_nm: 0.0
- generator: 1000122
  n: 9
  g_ini: 0.6691
  g_nm: 0.0
- generator: 1000125
  n: 9
  g_ini: 0.0759
  g_nm: 0.0
- generator: 1000126
  n: 9
  g_ini: 0.0078
  g_nm: 0.0
- generator: 1000128
  n: 9
  g_ini: 0.4026
  g_nm: 0.0
- generator: 1000129
  n: 9
  g_ini: 0.2704
  g_nm: 0.0
- generator: 1000132
  n: 9
  g_ini: 1.037
  g_nm: 0.0
- generator: 1000133
  n: 9
  g_ini: 0.0069
  g_nm: 0.0
- generator: 1000135
  n: 9
  g_ini: 0.1974
  g_nm: 0.0
- generator: 1000136
  n: 9
  g_ini: 2.3482
  g_nm: 0.0
- generator: 1000137
  n: 9
  g_ini: 1.7623
  g_nm: 0.0
- generator: 1000138
  n: 9
  g_ini: 2.6667
  g_nm: 0.0
- generator: 1000140
  n: 9
  g_ini: 2.3079
  g_nm: 0.0
- generator: 1000141
  n: 9
  g_ini: 1.4613
  g_nm: 0.0
