site: ../../../placement/data/sites/ecs/site.yaml
markers:
- id: 2
  x: 4.525
  y: 1.875
  theta: 0.124459
- id: 3
  x: 7.725
  y: 3.275
  theta: -1.570796
- id: 4
  x: 13.325
  y: 3.275
  theta: -1.570796
- id: 5
  x: 18.525
  y: 3.275
  theta: -1.570796
- id: 6
  x: 19.125
  y: 8.175
  theta: 0.079745
- id: 7
  x: 18.275
  y: 13.025
  theta: 1.446338
- id: 8
  x: 17.075
  y: 14.725
  theta: 1.491051
- id: 9
  x: 11.575
  y: 14.725
  theta: 1.570796
- id: 10
  x: 5.975
  y: 14.725
  theta: 1.570796
- id: 11
  x: 0.825
  y: 15.175
  theta: -0.0
- id: 12
  x: 5.325
  y: 16.275
  theta: -1.570796
- id: 13
  x: 9.025
  y: 17.225
  theta: -0.124459
- id: 14
  x: 13.775
  y: 16.375
  theta: -0.470189
- id: 15
  x: 18.925
  y: 16.275
  theta: -1.570796
- id: 18
  x: 20.775
  y: 12.525
  theta: -2.81742
- id: 19
  x: 21.025
  y: 7.225
  theta: -3.118433
- id: 20
  x: 21.975
  y: 3.975
  theta: -3.118433
- id: 21
  x: 19.425
  y: 1.625
  theta: 2.671404
- id: 22
  x: 14.325
  y: 1.525
  theta: 1.695255
- id: 23
  x: 9.425
  y: 0.725
  theta: 1.695255
provenance:
  algorithm: up
  params: {}
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 1.306014423076923
  scorer: sim
  k: 20
  candidates: 116
  candidate_indices:
  - 4
  - 9
  - 15
  - 21
  - 27
  - 33
  - 38
  - 44
  - 50
  - 56
  - 62
  - 67
  - 73
  - 79
  - 85
  - 91
  - 96
  - 102
  - 108
  - 114
  evaluations: 6
  seconds: 24.9238
  stats:
    shifts: 6
    best_shift: 4
