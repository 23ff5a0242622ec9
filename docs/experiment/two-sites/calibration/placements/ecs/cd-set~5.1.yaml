site: bundled:ecs
markers:
- id: 2
  x: 6.375
  y: 1.725
  theta: 1.570796
- id: 3
  x: 9.725
  y: 3.275
  theta: -1.570796
- id: 4
  x: 19.125
  y: 8.175
  theta: 0.079745
- id: 5
  x: 18.125
  y: 13.875
  theta: -0.0
- id: 6
  x: 12.575
  y: 14.725
  theta: 1.570796
- id: 7
  x: 9.575
  y: 14.725
  theta: 1.570796
- id: 8
  x: 2.375
  y: 14.725
  theta: 1.570796
- id: 9
  x: 2.525
  y: 16.525
  theta: -1.570796
- id: 10
  x: 5.325
  y: 16.275
  theta: -1.570796
- id: 11
  x: 8.925
  y: 16.275
  theta: -1.246624
- id: 12
  x: 12.825
  y: 16.275
  theta: -1.570796
- id: 13
  x: 16.375
  y: 16.175
  theta: -1.570796
- id: 14
  x: 18.925
  y: 16.275
  theta: -1.570796
- id: 15
  x: 9.875
  y: 1.725
  theta: 1.570796
- id: 18
  x: 12.925
  y: 3.275
  theta: -1.570796
- id: 19
  x: 21.025
  y: 5.625
  theta: -2.356194
- id: 20
  x: 12.425
  y: 16.275
  theta: -1.570796
- id: 21
  x: 8.525
  y: 16.275
  theta: -1.570796
- id: 22
  x: 13.325
  y: 1.525
  theta: 1.570796
- id: 23
  x: 4.525
  y: 2.475
  theta: -0.0
provenance:
  base: cd-set
  moved: 5
  copy: 1
  seed: 3000
