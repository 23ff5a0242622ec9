site: ../sites/ecs/site.yaml
markers:
- id: 2
  x: 7.425
  y: 0.725
  theta: 0.785398
- id: 3
  x: 6.375
  y: 1.725
  theta: 1.570796
- id: 4
  x: 9.725
  y: 3.275
  theta: -1.570796
- id: 5
  x: 13.325
  y: 3.275
  theta: -1.570796
- id: 6
  x: 15.175
  y: 3.475
  theta: -0.917487
- id: 7
  x: 19.125
  y: 8.175
  theta: 0.170532
- id: 8
  x: 19.225
  y: 11.925
  theta: 0.0
- id: 9
  x: 2.375
  y: 14.725
  theta: 1.570796
- id: 10
  x: 0.825
  y: 15.175
  theta: 0.027767
- id: 11
  x: 5.325
  y: 16.275
  theta: -1.570796
- id: 12
  x: 9.025
  y: 17.225
  theta: -0.397689
- id: 13
  x: 11.875
  y: 17.375
  theta: -2.094563
- id: 14
  x: 11.975
  y: 16.475
  theta: -2.960407
- id: 15
  x: 12.825
  y: 16.275
  theta: -1.570796
- id: 18
  x: 16.375
  y: 16.175
  theta: -1.570526
- id: 19
  x: 19.925
  y: 16.275
  theta: -1.570844
- id: 20
  x: 20.775
  y: 16.125
  theta: -2.743903
- id: 21
  x: 21.975
  y: 3.975
  theta: -2.854372
- id: 22
  x: 21.975
  y: 1.975
  theta: 3.141541
- id: 23
  x: 20.375
  y: 1.725
  theta: 1.566714
provenance:
  algorithm: gh
  params:
    lazy: false
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 1797.5
  scorer: set
  k: 20
  candidates: 116
  candidate_indices:
  - 0
  - 2
  - 11
  - 15
  - 17
  - 27
  - 31
  - 54
  - 56
  - 62
  - 67
  - 70
  - 71
  - 72
  - 76
  - 80
  - 81
  - 96
  - 98
  - 101
  evaluations: 2130
  seconds: 0.3648
