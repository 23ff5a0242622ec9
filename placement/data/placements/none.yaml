site: ../sites/ecs/site.yaml
markers: []
provenance:
  algorithm: none
  params: {}
  sample_fraction: null
  note: 'control: no markers'
