site: bundled:ecs
markers:
- id: 2
  x: 4.975
  y: 3.475
  theta: -0.565171
- id: 3
  x: 11.425
  y: 3.425
  theta: -2.660623
- id: 4
  x: 16.025
  y: 3.425
  theta: -2.660623
- id: 5
  x: 19.225
  y: 7.225
  theta: -0.0
- id: 6
  x: 19.125
  y: 8.175
  theta: 0.079745
- id: 7
  x: 19.125
  y: 10.975
  theta: -0.446106
- id: 8
  x: 18.825
  y: 14.175
  theta: -1.570796
- id: 9
  x: 8.625
  y: 14.625
  theta: 2.671404
- id: 10
  x: 7.775
  y: 14.475
  theta: 0.785398
- id: 11
  x: 0.825
  y: 15.175
  theta: -0.0
- id: 12
  x: 7.125
  y: 16.525
  theta: -1.846084
- id: 13
  x: 9.025
  y: 17.225
  theta: -0.124459
- id: 14
  x: 13.775
  y: 16.375
  theta: -0.470189
- id: 15
  x: 17.925
  y: 16.325
  theta: -2.587791
- id: 18
  x: 18.925
  y: 16.275
  theta: -1.570796
- id: 19
  x: 19.925
  y: 16.275
  theta: -1.570796
- id: 20
  x: 21.025
  y: 5.625
  theta: -2.356194
- id: 21
  x: 20.875
  y: 4.775
  theta: 2.040985
- id: 22
  x: 20.375
  y: 1.725
  theta: 1.570796
- id: 23
  x: 19.425
  y: 1.625
  theta: 2.671404
provenance:
  algorithm: cd
  params:
    sweeps: 1
  seed: 4
  sample_fraction: 0.05
  sample_seed: null
  score: 0.05354675328246339
  scorer: ekf
  k: 20
  candidates: 116
  candidate_indices:
  - 6
  - 13
  - 18
  - 26
  - 27
  - 30
  - 35
  - 47
  - 48
  - 56
  - 64
  - 67
  - 73
  - 78
  - 79
  - 80
  - 93
  - 94
  - 101
  - 102
  evaluations: 1921
  seconds: 0.0465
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
  - 0.05361189685829199
  - 0.05371143464103012
  - 0.0536634366753176
  - 0.05361189685829199
  - 0.05354675328246339
  - 0.05354675328246339
  - 0.05361189685829199
  - 0.05361189685829199
  - 0.05361189685829199
  - 0.05361189685829199
  recipe:
    placement: cd-ekf
    algorithm: cd
    scorer: ekf
    k: 20
    sample: 0.05
    runs: 10
