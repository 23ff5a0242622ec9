site: ../../sites/aces.yaml
markers:
- id: 2
  x: 25.475
  y: 32.125
  theta: -1.203494
- id: 3
  x: 12.975
  y: 32.925
  theta: -1.570796
- id: 4
  x: 16.975
  y: 32.825
  theta: -1.628641
- id: 5
  x: 19.975
  y: 32.775
  theta: -1.661274
- id: 6
  x: 27.225
  y: 8.175
  theta: 0.051315
- id: 7
  x: 27.375
  y: 14.125
  theta: -0.0
- id: 8
  x: 27.525
  y: 18.075
  theta: -0.0
- id: 9
  x: 27.725
  y: 25.075
  theta: -0.0
- id: 10
  x: 25.625
  y: 29.275
  theta: 0.052072
- id: 11
  x: 24.175
  y: 29.925
  theta: 1.570796
- id: 12
  x: 22.425
  y: 29.325
  theta: 1.570796
- id: 13
  x: 16.325
  y: 29.425
  theta: 1.667014
- id: 14
  x: 30.475
  y: 27.425
  theta: 1.910048
- id: 15
  x: 30.175
  y: 25.725
  theta: 3.141593
- id: 18
  x: 30.075
  y: 21.725
  theta: 3.141593
- id: 19
  x: 31.725
  y: 17.375
  theta: -3.118433
- id: 20
  x: 29.725
  y: 11.475
  theta: 3.141593
- id: 21
  x: 33.225
  y: 7.775
  theta: -1.570796
- id: 22
  x: 37.225
  y: 7.725
  theta: -1.661274
- id: 23
  x: 41.275
  y: 7.675
  theta: -1.829332
- id: 24
  x: 43.825
  y: 5.875
  theta: 1.907158
- id: 25
  x: 40.825
  y: 5.975
  theta: 1.570796
- id: 26
  x: 33.875
  y: 6.075
  theta: 1.570796
- id: 27
  x: 29.025
  y: 6.425
  theta: 1.631285
provenance:
  algorithm: gh
  params:
    lazy: false
    reuse: true
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 0.02265874721608125
  scorer: ekf-measured-waypoints
  k: 24
  candidates: 501
  candidate_indices:
  - 69
  - 128
  - 132
  - 135
  - 145
  - 151
  - 155
  - 162
  - 167
  - 169
  - 171
  - 177
  - 255
  - 257
  - 261
  - 267
  - 275
  - 282
  - 286
  - 290
  - 299
  - 302
  - 309
  - 315
  evaluations: 11748
  seconds: 0.1002
  stats: {}
  recipe:
    placement: gh-ekf-measured-waypoints
    algorithm: gh
    scorer: ekf-measured-waypoints
    k: 24
    sample: 0.05
