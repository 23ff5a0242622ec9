site: ../../../../../placement/data/sites/ecs/site.yaml
markers: []
provenance:
  algorithm: none
  note: 'control: no markers'
  recipe:
    placement: none
    algorithm: none
    scorer: ''
