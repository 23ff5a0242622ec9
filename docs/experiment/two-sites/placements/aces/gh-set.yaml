site: ../../sites/aces.yaml
markers:
- id: 2
  x: 25.775
  y: 33.075
  theta: -0.460661
- id: 3
  x: 11.975
  y: 32.925
  theta: -1.570796
- id: 4
  x: 14.975
  y: 32.875
  theta: -1.599743
- id: 5
  x: 18.975
  y: 32.775
  theta: -1.570796
- id: 6
  x: 20.975
  y: 32.725
  theta: -1.570796
- id: 7
  x: 27.225
  y: 8.175
  theta: 0.051315
- id: 8
  x: 27.375
  y: 13.125
  theta: -0.0
- id: 9
  x: 27.525
  y: 18.075
  theta: -0.0
- id: 10
  x: 27.975
  y: 27.025
  theta: 0.016873
- id: 11
  x: 25.625
  y: 29.275
  theta: 0.052072
- id: 12
  x: 25.175
  y: 29.925
  theta: 1.570796
- id: 13
  x: 22.425
  y: 29.325
  theta: 1.570796
- id: 14
  x: 17.325
  y: 29.425
  theta: 1.570796
- id: 15
  x: 10.325
  y: 29.625
  theta: 1.570796
- id: 18
  x: 30.175
  y: 25.725
  theta: 3.141593
- id: 19
  x: 30.125
  y: 23.725
  theta: 3.141593
- id: 20
  x: 31.525
  y: 18.375
  theta: 2.603949
- id: 21
  x: 31.725
  y: 17.375
  theta: -3.118433
- id: 22
  x: 35.225
  y: 7.725
  theta: -1.570796
- id: 23
  x: 39.225
  y: 7.675
  theta: -1.543365
- id: 24
  x: 41.825
  y: 5.925
  theta: 1.124691
- id: 25
  x: 30.225
  y: 6.375
  theta: 0.204955
- id: 26
  x: 29.025
  y: 6.425
  theta: 1.631285
- id: 27
  x: 48.075
  y: 6.975
  theta: 3.047875
provenance:
  algorithm: gh
  params:
    lazy: false
    reuse: true
  seed: 0
  sample_fraction: 0.05
  sample_seed: null
  score: 4707.5
  scorer: set
  k: 24
  candidates: 501
  candidate_indices:
  - 70
  - 127
  - 130
  - 134
  - 136
  - 145
  - 150
  - 155
  - 164
  - 167
  - 168
  - 171
  - 176
  - 183
  - 257
  - 259
  - 266
  - 267
  - 284
  - 288
  - 301
  - 314
  - 315
  - 496
  evaluations: 6382
  seconds: 8.9449
  stats: {}
  recipe:
    placement: gh-set
    algorithm: gh
    scorer: set
    k: 24
    sample: 0.05
