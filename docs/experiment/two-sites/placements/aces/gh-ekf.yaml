site: ../../sites/aces.yaml
markers:
- id: 2
  x: 23.475
  y: 32.075
  theta: -1.158815
- id: 3
  x: 25.475
  y: 32.125
  theta: -1.203494
- id: 4
  x: 12.975
  y: 32.925
  theta: -1.570796
- id: 5
  x: 14.975
  y: 32.875
  theta: -1.599743
- id: 6
  x: 22.925
  y: 32.675
  theta: -2.446281
- id: 7
  x: 27.975
  y: 27.025
  theta: 0.016873
- id: 8
  x: 27.175
  y: 27.625
  theta: 1.154562
- id: 9
  x: 23.225
  y: 29.775
  theta: 1.837989
- id: 10
  x: 17.325
  y: 29.425
  theta: 1.570796
- id: 11
  x: 12.325
  y: 29.575
  theta: 1.570796
- id: 12
  x: 30.175
  y: 24.725
  theta: -3.026287
- id: 13
  x: 30.125
  y: 22.725
  theta: 3.089521
- id: 14
  x: 31.525
  y: 18.375
  theta: 2.603949
- id: 15
  x: 31.725
  y: 17.375
  theta: -3.118433
- id: 18
  x: 29.875
  y: 15.175
  theta: 3.141593
- id: 19
  x: 29.975
  y: 12.375
  theta: 2.77429
- id: 20
  x: 29.725
  y: 11.475
  theta: 3.141593
- id: 21
  x: 33.225
  y: 7.775
  theta: -1.570796
- id: 22
  x: 35.225
  y: 7.725
  theta: -1.570796
- id: 23
  x: 39.225
  y: 7.675
  theta: -1.543365
- id: 24
  x: 41.275
  y: 7.675
  theta: -1.829332
- id: 25
  x: 37.825
  y: 6.025
  theta: 1.54185
- id: 26
  x: 31.175
  y: 5.125
  theta: 1.829332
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
  score: 0.06959440443690303
  scorer: ekf
  k: 24
  candidates: 501
  candidate_indices:
  - 67
  - 69
  - 128
  - 130
  - 138
  - 164
  - 165
  - 170
  - 176
  - 181
  - 258
  - 260
  - 266
  - 267
  - 271
  - 274
  - 275
  - 282
  - 284
  - 288
  - 290
  - 305
  - 312
  - 315
  evaluations: 11748
  seconds: 0.294
  stats: {}
  recipe:
    placement: gh-ekf
    algorithm: gh
    scorer: ekf
    k: 24
    sample: 0.05
