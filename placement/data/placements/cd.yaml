site: ../sites/ecs/site.yaml
markers:
- id: 2
  x: 6.375
  y: 1.725
  theta: 1.570796
- id: 3
  x: 9.725
  y: 3.275
  theta: -1.570796
- id: 4
  x: 11.425
  y: 3.425
  theta: -2.235944
- id: 5
  x: 18.975
  y: 4.425
  theta: -0.252849
- id: 6
  x: 19.125
  y: 8.175
  theta: 0.170532
- id: 7
  x: 18.125
  y: 13.875
  theta: -0.129637
- id: 8
  x: 9.575
  y: 14.725
  theta: 1.570796
- id: 9
  x: 2.375
  y: 14.725
  theta: 1.570796
- id: 10
  x: 5.325
  y: 16.275
  theta: -1.570796
- id: 11
  x: 8.925
  y: 16.275
  theta: -1.123711
- id: 12
  x: 12.825
  y: 16.275
  theta: -1.570796
- id: 13
  x: 16.375
  y: 16.175
  theta: -1.570526
- id: 14
  x: 19.925
  y: 16.275
  theta: -1.570844
- id: 15
  x: 21.025
  y: 14.325
  theta: 2.795466
- id: 18
  x: 20.875
  y: 8.975
  theta: 3.141593
- id: 19
  x: 21.025
  y: 5.625
  theta: -2.523254
- id: 20
  x: 18.575
  y: 1.475
  theta: 0.952458
- id: 21
  x: 16.175
  y: 1.725
  theta: 1.416234
- id: 22
  x: 13.325
  y: 1.525
  theta: 1.570796
- id: 23
  x: 9.425
  y: 0.725
  theta: 1.968486
provenance:
  algorithm: cd
  params:
    sweeps: 1
  seed: 8
  sample_fraction: 0.05
  sample_seed: null
  score: 1227.25
  scorer: set
  k: 20
  candidates: 116
  candidate_indices:
  - 2
  - 11
  - 13
  - 23
  - 27
  - 34
  - 46
  - 54
  - 62
  - 66
  - 72
  - 76
  - 80
  - 83
  - 89
  - 93
  - 103
  - 106
  - 109
  - 114
  evaluations: 1921
  seconds: 0.2359
  runs: 10
  run_seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
  - 9
  run_scores:
  - 1265.5
  - 1272.5
  - 1404.0
  - 1277.75
  - 1426.75
  - 1303.25
  - 1431.75
  - 1373.25
  - 1227.25
  - 1347.25
