site: bundled:ecs
markers:
- id: 2
  x: 9.725
  y: 3.275
  theta: -1.570796
- id: 3
  x: 14.325
  y: 3.275
  theta: -1.570796
- id: 4
  x: 16.025
  y: 3.425
  theta: -2.660623
- id: 5
  x: 18.975
  y: 4.425
  theta: -0.02316
- id: 6
  x: 19.125
  y: 8.175
  theta: 0.079745
- id: 7
  x: 14.175
  y: 14.725
  theta: 1.570796
- id: 8
  x: 10.575
  y: 14.725
  theta: 1.570796
- id: 9
  x: 3.375
  y: 14.725
  theta: 1.499669
- id: 10
  x: 0.825
  y: 16.175
  theta: -0.275288
- id: 11
  x: 4.325
  y: 16.275
  theta: -1.570796
- id: 12
  x: 6.325
  y: 16.275
  theta: -1.043934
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
  y: 13.525
  theta: 3.141593
- id: 19
  x: 20.875
  y: 9.975
  theta: 3.141593
- id: 20
  x: 21.025
  y: 5.625
  theta: -2.356194
- id: 21
  x: 20.375
  y: 1.725
  theta: 1.570796
- id: 22
  x: 17.775
  y: 1.725
  theta: 1.570796
- id: 23
  x: 10.475
  y: 1.725
  theta: 1.570796
provenance:
  algorithm: gh
  params:
    lazy: false
    reuse: true
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 0.022947126716190862
  scorer: ekf-measured-waypoints
  k: 20
  candidates: 116
  candidate_indices:
  - 11
  - 16
  - 18
  - 23
  - 27
  - 41
  - 45
  - 53
  - 57
  - 61
  - 63
  - 67
  - 73
  - 79
  - 84
  - 88
  - 93
  - 101
  - 104
  - 112
  evaluations: 2130
  seconds: 2.6739
  stats: {}
  recipe:
    placement: gh-ekf-measured-waypoints
    algorithm: gh
    scorer: ekf-measured-waypoints
    k: 20
    sample: 0.05
