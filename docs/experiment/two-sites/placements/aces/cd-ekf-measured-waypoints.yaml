site: ../../sites/aces.yaml
markers:
- id: 2
  x: 25.475
  y: 32.125
  theta: -1.203494
- id: 3
  x: 15.975
  y: 32.825
  theta: -1.570796
- id: 4
  x: 19.975
  y: 32.775
  theta: -1.661274
- id: 5
  x: 27.125
  y: 9.125
  theta: -0.211374
- id: 6
  x: 27.375
  y: 14.125
  theta: -0.0
- id: 7
  x: 27.525
  y: 18.075
  theta: -0.0
- id: 8
  x: 27.625
  y: 21.075
  theta: 0.049243
- id: 9
  x: 27.725
  y: 25.075
  theta: -0.0
- id: 10
  x: 27.175
  y: 27.625
  theta: 1.154562
- id: 11
  x: 23.225
  y: 29.775
  theta: 1.837989
- id: 12
  x: 16.325
  y: 29.425
  theta: 1.667014
- id: 13
  x: 13.325
  y: 29.525
  theta: 1.455491
- id: 14
  x: 32.425
  y: 29.725
  theta: 2.867092
- id: 15
  x: 30.175
  y: 25.725
  theta: 3.141593
- id: 18
  x: 30.075
  y: 21.725
  theta: 3.141593
- id: 19
  x: 29.875
  y: 15.175
  theta: 3.141593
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
  algorithm: cd
  params:
    sweeps: 1
  seed: 1
  sample_fraction: 0.05
  sample_seed: null
  score: 0.022309317441849556
  scorer: ekf-measured-waypoints
  k: 24
  candidates: 501
  candidate_indices:
  - 69
  - 131
  - 135
  - 146
  - 151
  - 155
  - 158
  - 162
  - 165
  - 170
  - 177
  - 180
  - 252
  - 257
  - 261
  - 271
  - 275
  - 282
  - 286
  - 290
  - 299
  - 302
  - 309
  - 315
  evaluations: 11449
  seconds: 0.0922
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
  - 0.022419986969326004
  - 0.022309317441849556
  - 0.022386863774974976
  - 0.022730792250531352
  - 0.022615817513391014
  - 0.02255408255345927
  - 0.022648178150025438
  - 0.022333818536449394
  - 0.02238208153036541
  - 0.02262127372707614
  recipe:
    placement: cd-ekf-measured-waypoints
    algorithm: cd
    scorer: ekf-measured-waypoints
    k: 24
    sample: 0.05
    runs: 10
