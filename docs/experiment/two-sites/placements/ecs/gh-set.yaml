site: bundled:ecs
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
  x: 10.575
  y: 3.475
  theta: -0.565171
- id: 5
  x: 19.125
  y: 8.175
  theta: 0.079745
- id: 6
  x: 18.125
  y: 13.875
  theta: -0.0
- id: 7
  x: 16.125
  y: 14.825
  theta: 1.570796
- id: 8
  x: 12.575
  y: 14.725
  theta: 1.570796
- id: 9
  x: 7.775
  y: 14.475
  theta: 0.785398
- id: 10
  x: 0.825
  y: 15.175
  theta: -0.0
- id: 11
  x: 1.725
  y: 16.275
  theta: -1.570796
- id: 12
  x: 5.325
  y: 16.275
  theta: -1.570796
- id: 13
  x: 8.925
  y: 16.275
  theta: -1.246624
- id: 14
  x: 17.925
  y: 16.325
  theta: -2.587791
- id: 15
  x: 18.925
  y: 16.275
  theta: -1.570796
- id: 18
  x: 19.925
  y: 16.275
  theta: -1.570796
- id: 19
  x: 21.025
  y: 5.625
  theta: -2.356194
- id: 20
  x: 21.975
  y: 3.975
  theta: -3.118433
- id: 21
  x: 16.175
  y: 1.725
  theta: 1.499669
- id: 22
  x: 13.325
  y: 1.525
  theta: 1.570796
- id: 23
  x: 9.425
  y: 0.725
  theta: 1.695255
provenance:
  algorithm: gh
  params:
    lazy: false
    reuse: true
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 1449.5
  scorer: set
  k: 20
  candidates: 116
  candidate_indices:
  - 2
  - 11
  - 12
  - 27
  - 34
  - 39
  - 43
  - 48
  - 56
  - 58
  - 62
  - 66
  - 78
  - 79
  - 80
  - 93
  - 96
  - 106
  - 109
  - 114
  evaluations: 648
  seconds: 6.9511
  stats: {}
  recipe:
    placement: gh-set
    algorithm: gh
    scorer: set
    k: 20
    sample: 0.05
