site: bundled:ecs
markers:
- id: 2
  x: 7.425
  y: 0.725
  theta: 0.785398
- id: 3
  x: 7.375
  y: 1.725
  theta: 1.043934
- id: 4
  x: 6.375
  y: 1.725
  theta: 1.570796
- id: 5
  x: 10.575
  y: 3.475
  theta: -0.565171
- id: 6
  x: 15.175
  y: 3.475
  theta: -0.565171
- id: 7
  x: 19.225
  y: 3.625
  theta: 0.179745
- id: 8
  x: 19.225
  y: 5.225
  theta: -0.0
- id: 9
  x: 18.825
  y: 14.175
  theta: -1.570796
- id: 10
  x: 15.125
  y: 14.825
  theta: 1.570796
- id: 11
  x: 14.175
  y: 14.725
  theta: 1.570796
- id: 12
  x: 11.575
  y: 14.725
  theta: 1.570796
- id: 13
  x: 8.625
  y: 14.625
  theta: 2.671404
- id: 14
  x: 7.775
  y: 14.475
  theta: 0.785398
- id: 15
  x: 4.175
  y: 14.475
  theta: 1.570796
- id: 18
  x: 3.375
  y: 14.725
  theta: 1.499669
- id: 19
  x: 6.325
  y: 16.275
  theta: -1.043934
- id: 20
  x: 13.775
  y: 16.375
  theta: -0.470189
- id: 21
  x: 19.925
  y: 16.275
  theta: -1.570796
- id: 22
  x: 21.025
  y: 5.625
  theta: -2.356194
- id: 23
  x: 20.875
  y: 4.775
  theta: 2.040985
provenance:
  algorithm: gh
  params:
    lazy: false
    reuse: true
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 516.5
  scorer: max-patch
  k: 20
  candidates: 116
  candidate_indices:
  - 0
  - 1
  - 2
  - 12
  - 17
  - 22
  - 24
  - 35
  - 40
  - 41
  - 44
  - 47
  - 48
  - 52
  - 53
  - 63
  - 73
  - 80
  - 93
  - 94
  evaluations: 2130
  seconds: 2.3916
  stats: {}
