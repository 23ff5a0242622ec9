site: bundled:ecs
markers:
- id: 2
  x: 13.775
  y: 14.475
  theta: 2.052029
- id: 3
  x: 2.775
  y: 14.725
  theta: 1.570796
- id: 4
  x: 20.875
  y: 10.375
  theta: 3.141593
- id: 5
  x: 9.325
  y: 3.275
  theta: -1.570796
- id: 6
  x: 13.425
  y: 16.275
  theta: -1.570796
- id: 7
  x: 6.775
  y: 1.725
  theta: 1.570796
- id: 8
  x: 11.925
  y: 3.275
  theta: -1.570796
- id: 9
  x: 5.775
  y: 1.725
  theta: 1.570796
- id: 10
  x: 7.375
  y: 14.725
  theta: 1.570796
- id: 11
  x: 20.775
  y: 4.225
  theta: -2.61473
- id: 12
  x: 2.925
  y: 16.275
  theta: -1.894969
- id: 13
  x: 19.225
  y: 11.525
  theta: -0.0
- id: 14
  x: 21.025
  y: 6.625
  theta: 2.66036
- id: 15
  x: 9.975
  y: 14.725
  theta: 1.570796
- id: 18
  x: 19.125
  y: 3.275
  theta: -1.246624
- id: 19
  x: 21.025
  y: 12.125
  theta: 3.141593
- id: 20
  x: 21.975
  y: 2.375
  theta: 3.141593
- id: 21
  x: 18.975
  y: 1.475
  theta: 1.570796
- id: 22
  x: 20.875
  y: 9.375
  theta: 3.141593
- id: 23
  x: 18.975
  y: 9.675
  theta: -0.0
provenance:
  base: random
  k: 20
  copy: 0
  seed: 3000
