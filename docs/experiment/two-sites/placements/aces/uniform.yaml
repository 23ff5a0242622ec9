site: ../../sites/aces.yaml
markers:
- id: 2
  x: 32.125
  y: 50.075
  theta: -2.633502
- id: 3
  x: 44.325
  y: 48.525
  theta: 1.518725
- id: 4
  x: 30.575
  y: 39.875
  theta: 2.994038
- id: 5
  x: 43.925
  y: 32.325
  theta: -1.593956
- id: 6
  x: 28.425
  y: 47.075
  theta: -0.061692
- id: 7
  x: 12.575
  y: 48.175
  theta: 1.518725
- id: 8
  x: 11.975
  y: 32.925
  theta: -1.570796
- id: 9
  x: 27.275
  y: 11.125
  theta: -0.0
- id: 10
  x: 24.175
  y: 29.925
  theta: 1.570796
- id: 11
  x: 9.025
  y: 24.625
  theta: 2.671679
- id: 12
  x: 13.475
  y: 8.825
  theta: -1.295509
- id: 13
  x: 46.275
  y: 19.175
  theta: -0.0
- id: 14
  x: 32.425
  y: 29.725
  theta: 2.867092
- id: 15
  x: 30.125
  y: 13.275
  theta: 2.959051
- id: 18
  x: 45.275
  y: 7.575
  theta: -1.570796
- id: 19
  x: 29.025
  y: 6.425
  theta: 1.631285
- id: 20
  x: 8.375
  y: 6.725
  theta: 1.570796
- id: 21
  x: 6.525
  y: 18.825
  theta: -0.0
- id: 22
  x: 7.975
  y: 34.375
  theta: 0.673279
- id: 23
  x: 9.425
  y: 54.125
  theta: -1.890355
- id: 24
  x: 27.925
  y: 51.625
  theta: -1.423242
- id: 25
  x: 47.775
  y: 50.075
  theta: -1.246624
- id: 26
  x: 48.625
  y: 36.175
  theta: -2.957098
- id: 27
  x: 47.975
  y: 19.875
  theta: 3.141593
provenance:
  algorithm: up
  params: {}
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 703591.75
  scorer: set
  k: 24
  candidates: 501
  candidate_indices:
  - 2
  - 22
  - 43
  - 64
  - 85
  - 106
  - 127
  - 148
  - 169
  - 189
  - 210
  - 231
  - 252
  - 273
  - 294
  - 315
  - 336
  - 356
  - 377
  - 398
  - 419
  - 440
  - 461
  - 482
  evaluations: 21
  seconds: 0.4387
  stats:
    shifts: 21
    best_shift: 2
  recipe:
    placement: uniform
    algorithm: up
    scorer: set
    k: 24
    sample: 0.05
