site: bundled:ecs
markers:
- id: 2
  x: 19.225
  y: 6.825
  theta: -0.0
- id: 3
  x: 11.425
  y: 3.425
  theta: -2.660623
- id: 4
  x: 16.025
  y: 3.425
  theta: -2.660623
- id: 5
  x: 19.125
  y: 8.775
  theta: -0.0
- id: 6
  x: 19.125
  y: 10.975
  theta: -0.446106
- id: 7
  x: 13.375
  y: 14.475
  theta: 1.570796
- id: 8
  x: 7.775
  y: 14.475
  theta: 0.785398
- id: 9
  x: 4.975
  y: 14.725
  theta: 1.570796
- id: 10
  x: 0.825
  y: 15.175
  theta: -0.0
- id: 11
  x: 14.225
  y: 16.525
  theta: -1.570796
- id: 12
  x: 9.025
  y: 17.225
  theta: -0.124459
- id: 13
  x: 13.775
  y: 16.375
  theta: -0.470189
- id: 14
  x: 17.125
  y: 16.525
  theta: -1.089564
- id: 15
  x: 19.925
  y: 16.275
  theta: -1.570796
- id: 18
  x: 20.775
  y: 12.525
  theta: -2.81742
- id: 19
  x: 21.025
  y: 7.225
  theta: -3.118433
- id: 20
  x: 21.025
  y: 5.025
  theta: 3.141593
- id: 21
  x: 7.425
  y: 1.325
  theta: -0.0
- id: 22
  x: 19.425
  y: 1.625
  theta: 2.671404
- id: 23
  x: 12.325
  y: 1.525
  theta: 1.570796
provenance:
  base: cd-ekf-measured
  moved: 5
  copy: 0
  seed: 3000
