site: bundled:ecs
markers:
- id: 2
  x: 7.825
  y: 0.725
  theta: 1.570796
- id: 3
  x: 11.975
  y: 14.725
  theta: 1.570796
- id: 4
  x: 20.875
  y: 8.375
  theta: 3.141593
- id: 5
  x: 7.525
  y: 16.275
  theta: -1.570796
- id: 6
  x: 9.325
  y: 3.275
  theta: -1.570796
- id: 7
  x: 16.925
  y: 16.275
  theta: -0.932462
- id: 8
  x: 18.975
  y: 1.475
  theta: 1.570796
- id: 9
  x: 5.925
  y: 16.275
  theta: -1.570796
- id: 10
  x: 10.475
  y: 17.375
  theta: -1.570796
- id: 11
  x: 5.775
  y: 1.725
  theta: 1.570796
- id: 12
  x: 6.325
  y: 3.275
  theta: -1.570796
- id: 13
  x: 9.975
  y: 14.725
  theta: 1.570796
- id: 14
  x: 9.575
  y: 0.975
  theta: 3.141593
- id: 15
  x: 13.725
  y: 1.525
  theta: 1.570796
- id: 18
  x: 20.775
  y: 4.225
  theta: -2.61473
- id: 19
  x: 15.975
  y: 16.175
  theta: -1.570796
- id: 20
  x: 18.675
  y: 13.025
  theta: 1.570796
- id: 21
  x: 15.575
  y: 1.725
  theta: 1.570796
- id: 22
  x: 9.875
  y: 1.725
  theta: 1.570796
- id: 23
  x: 18.475
  y: 14.725
  theta: 1.570796
provenance:
  base: random
  k: 20
  copy: 1
  seed: 3000
