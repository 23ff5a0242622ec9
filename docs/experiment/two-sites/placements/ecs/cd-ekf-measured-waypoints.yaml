site: bundled:ecs
markers:
- id: 2
  x: 7.375
  y: 1.725
  theta: 1.043934
- id: 3
  x: 11.425
  y: 3.425
  theta: -2.660623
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
  y: 9.175
  theta: 0.071127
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
  x: 20.775
  y: 6.425
  theta: 2.961847
- id: 21
  x: 21.975
  y: 2.975
  theta: 3.141593
- id: 22
  x: 17.775
  y: 1.725
  theta: 1.570796
- id: 23
  x: 12.325
  y: 1.525
  theta: 1.570796
provenance:
  algorithm: cd
  params:
    sweeps: 1
  seed: 8
  sample_fraction: 0.05
  sample_seed: null
  score: 0.0229803595787008
  scorer: ekf-measured-waypoints
  k: 20
  candidates: 116
  candidate_indices:
  - 1
  - 13
  - 18
  - 23
  - 28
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
  - 92
  - 97
  - 104
  - 110
  evaluations: 1921
  seconds: 0.0127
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
  - 0.023362035465659396
  - 0.023125312297758934
  - 0.023044513476132265
  - 0.023452943884126314
  - 0.023310658663696866
  - 0.023281327131751905
  - 0.023388055155512236
  - 0.02302091070616706
  - 0.0229803595787008
  - 0.023112985009037492
  recipe:
    placement: cd-ekf-measured-waypoints
    algorithm: cd
    scorer: ekf-measured-waypoints
    k: 20
    sample: 0.05
    runs: 10
