site: ../../sites/aces.yaml
markers:
- id: 2
  x: 32.425
  y: 32.675
  theta: -3.005253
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
  x: 14.325
  y: 29.525
  theta: 1.570796
- id: 18
  x: 10.325
  y: 29.625
  theta: 1.570796
- id: 19
  x: 30.125
  y: 23.725
  theta: 3.141593
- id: 20
  x: 31.675
  y: 19.325
  theta: 3.141593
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
  x: 42.825
  y: 5.975
  theta: 1.535647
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
  algorithm: cd
  params:
    sweeps: 1
  seed: 6
  sample_fraction: 0.05
  sample_seed: null
  score: 4070.5
  scorer: set
  k: 24
  candidates: 501
  candidate_indices:
  - 51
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
  - 179
  - 183
  - 259
  - 265
  - 267
  - 284
  - 288
  - 300
  - 314
  - 315
  - 496
  evaluations: 11449
  seconds: 6.6411
  stats: {}
  runs: 10
  run_seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  - 8
  - 9
  run_scores:
  - 7955.5
  - 4985.5
  - 4822.25
  - 5841.75
  - 8242.25
  - 6747.25
  - 4070.5
  - 5005.25
  - 5217.25
  - 4679.5
  recipe:
    placement: cd-set
    algorithm: cd
    scorer: set
    k: 24
    sample: 0.05
    runs: 10
