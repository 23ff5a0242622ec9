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
  x: 20.775
  y: 13.925
  theta: 3.141593
- id: 8
  x: 2.375
  y: 14.725
  theta: 1.570796
- id: 9
  x: 2.525
  y: 16.525
  theta: -1.570796
- id: 10
  x: 16.525
  y: 3.275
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
  x: 20.775
  y: 1.725
  theta: 1.043934
- id: 14
  x: 18.925
  y: 16.275
  theta: -1.570796
- id: 15
  x: 19.925
  y: 16.275
  theta: -1.570796
- id: 18
  x: 20.875
  y: 8.975
  theta: 3.141593
- id: 19
  x: 6.325
  y: 3.275
  theta: -1.570796
- id: 20
  x: 21.975
  y: 3.975
  theta: -3.118433
- id: 21
  x: 16.175
  y: 1.725
  theta: 1.499669
- id: 22
  x: 13.325
  y: 1.525
  theta: 1.570796
- id: 23
  x: 5.525
  y: 3.525
  theta: -1.570796
provenance:
  base: cd-set
  moved: 5
  copy: 0
  seed: 3000
