# Language to motion for the smoke experiment: small and short.
defaults:
  - l2m
  - _self_
net:
  decoder_units: 64
  components: 4
generation:
  samples: 3
  max_length: 20
