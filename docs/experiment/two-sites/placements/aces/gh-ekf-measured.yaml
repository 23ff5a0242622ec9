site: ../../sites/aces.yaml
markers:
- id: 2
  x: 24.475
  y: 32.075
  theta: -1.633872
- id: 3
  x: 25.475
  y: 32.125
  theta: -1.203494
- id: 4
  x: 14.975
  y: 32.875
  theta: -1.599743
- id: 5
  x: 19.975
  y: 32.775
  theta: -1.661274
- id: 6
  x: 27.125
  y: 9.125
  theta: -0.211374
- id: 7
  x: 27.275
  y: 11.125
  theta: -0.0
- id: 8
  x: 27.375
  y: 15.125
  theta: 0.136339
- id: 9
  x: 27.625
  y: 21.075
  theta: 0.049243
- id: 10
  x: 27.725
  y: 26.075
  theta: -0.038587
- id: 11
  x: 27.175
  y: 27.625
  theta: 1.154562
- id: 12
  x: 23.225
  y: 29.775
  theta: 1.837989
- id: 13
  x: 16.325
  y: 29.425
  theta: 1.667014
- id: 14
  x: 13.325
  y: 29.525
  theta: 1.455491
- id: 15
  x: 30.475
  y: 27.425
  theta: 1.910048
- id: 18
  x: 30.125
  y: 23.725
  theta: 3.141593
- id: 19
  x: 31.525
  y: 18.375
  theta: 2.603949
- id: 20
  x: 29.975
  y: 12.375
  theta: 2.77429
- id: 21
  x: 32.225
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
  x: 35.825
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
  score: 0.049766587623715455
  scorer: ekf-measured
  k: 24
  candidates: 501
  candidate_indices:
  - 68
  - 69
  - 130
  - 135
  - 146
  - 148
  - 152
  - 158
  - 163
  - 165
  - 170
  - 177
  - 180
  - 255
  - 259
  - 266
  - 274
  - 281
  - 286
  - 290
  - 299
  - 307
  - 309
  - 315
  evaluations: 11748
  seconds: 0.1031
  stats: {}
