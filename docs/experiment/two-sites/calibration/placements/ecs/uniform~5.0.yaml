site: bundled:ecs
markers:
- id: 2
  x: 4.525
  y: 2.875
  theta: -0.0
- id: 3
  x: 8.725
  y: 3.275
  theta: -1.570796
- id: 4
  x: 14.325
  y: 3.275
  theta: -1.570796
- id: 5
  x: 19.225
  y: 3.625
  theta: 0.179745
- id: 6
  x: 19.125
  y: 9.175
  theta: 0.071127
- id: 7
  x: 13.925
  y: 3.275
  theta: -1.570796
- id: 8
  x: 16.125
  y: 14.825
  theta: 1.570796
- id: 9
  x: 10.575
  y: 14.725
  theta: 1.570796
- id: 10
  x: 4.975
  y: 14.725
  theta: 1.570796
- id: 11
  x: 0.825
  y: 16.175
  theta: -0.275288
- id: 12
  x: 19.225
  y: 6.825
  theta: -0.0
- id: 13
  x: 6.325
  y: 3.275
  theta: -1.570796
- id: 14
  x: 21.975
  y: 3.375
  theta: 3.141593
- id: 15
  x: 19.925
  y: 16.275
  theta: -1.570796
- id: 18
  x: 21.025
  y: 11.725
  theta: 3.017134
- id: 19
  x: 20.775
  y: 6.425
  theta: 2.961847
- id: 20
  x: 21.975
  y: 2.975
  theta: 3.141593
- id: 21
  x: 18.575
  y: 1.475
  theta: 0.785398
- id: 22
  x: 18.475
  y: 14.725
  theta: 1.570796
- id: 23
  x: 8.425
  y: 0.725
  theta: 1.570796
provenance:
  base: uniform
  moved: 5
  copy: 0
  seed: 3000
