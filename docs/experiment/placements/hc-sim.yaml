site: ../../../placement/data/sites/ecs/site.yaml
markers:
- id: 2
  x: 5.375
  y: 1.725
  theta: 1.570796
- id: 3
  x: 4.525
  y: 1.875
  theta: 0.124459
- id: 4
  x: 7.725
  y: 3.275
  theta: -1.570796
- id: 5
  x: 13.325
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
  x: 11.575
  y: 14.725
  theta: 1.570796
- id: 9
  x: 7.775
  y: 14.475
  theta: 0.785398
- id: 10
  x: 5.975
  y: 14.725
  theta: 1.570796
- id: 11
  x: 12.825
  y: 16.275
  theta: -1.570796
- id: 12
  x: 13.775
  y: 16.375
  theta: -0.470189
- id: 13
  x: 18.925
  y: 16.275
  theta: -1.570796
- id: 14
  x: 20.775
  y: 12.525
  theta: -2.81742
- id: 15
  x: 21.025
  y: 7.225
  theta: -3.118433
- id: 18
  x: 20.875
  y: 4.775
  theta: 2.040985
- id: 19
  x: 21.975
  y: 3.975
  theta: -3.118433
- id: 20
  x: 19.425
  y: 1.625
  theta: 2.671404
- id: 21
  x: 15.175
  y: 1.725
  theta: 1.570796
- id: 22
  x: 14.325
  y: 1.525
  theta: 1.695255
- id: 23
  x: 9.425
  y: 0.725
  theta: 1.695255
provenance:
  algorithm: hc-sim
  params:
    start: up-sim
    evaluations: 24
    accepted: 6
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 0.7815721153846154
  scorer: sim (M=8, seeds 2000..)
  k: 20
  candidates: 116
  candidate_indices:
  - 3
  - 4
  - 9
  - 15
  - 27
  - 33
  - 44
  - 48
  - 50
  - 72
  - 73
  - 79
  - 85
  - 91
  - 94
  - 96
  - 102
  - 107
  - 108
  - 114
