site: bundled:ecs
markers: []
provenance:
  algorithm: none
  note: 'control: no markers'
  recipe:
    placement: none
    algorithm: none
    scorer: ''
