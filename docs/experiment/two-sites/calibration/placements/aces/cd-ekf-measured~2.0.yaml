site: ../../../sites/aces.yaml
markers:
- id: 2
  x: 44.575
  y: 32.325
  theta: -1.807561
- id: 3
  x: 13.975
  y: 32.875
  theta: -1.570796
- id: 4
  x: 18.975
  y: 32.775
  theta: -1.570796
- id: 5
  x: 20.975
  y: 32.725
  theta: -1.570796
- id: 6
  x: 27.125
  y: 9.125
  theta: -0.211374
- id: 7
  x: 27.325
  y: 12.125
  theta: -0.0
- id: 8
  x: 27.525
  y: 18.075
  theta: -0.0
- id: 9
  x: 27.625
  y: 21.075
  theta: 0.049243
- id: 10
  x: 27.725
  y: 25.075
  theta: -0.0
- id: 11
  x: 27.175
  y: 27.625
  theta: 1.154562
- id: 12
  x: 23.225
  y: 29.775
  theta: 1.837989
- id: 13
  x: 17.325
  y: 29.425
  theta: 1.570796
- id: 14
  x: 14.325
  y: 29.525
  theta: 1.570796
- id: 15
  x: 30.475
  y: 27.425
  theta: 1.910048
- id: 18
  x: 30.125
  y: 23.725
  theta: 3.141593
- id: 19
  x: 29.875
  y: 16.175
  theta: 3.029048
- id: 20
  x: 29.975
  y: 12.375
  theta: 2.77429
- id: 21
  x: 33.225
  y: 7.775
  theta: -1.570796
- id: 22
  x: 37.225
  y: 7.725
  theta: -1.661274
- id: 23
  x: 40.275
  y: 7.625
  theta: -1.708782
- id: 24
  x: 43.825
  y: 5.875
  theta: 1.907158
- id: 25
  x: 27.675
  y: 23.725
  theta: -0.0
- id: 26
  x: 34.875
  y: 5.975
  theta: 1.661274
- id: 27
  x: 29.025
  y: 6.425
  theta: 1.631285
provenance:
  base: cd-ekf-measured
  moved: 2
  copy: 0
  seed: 3000
