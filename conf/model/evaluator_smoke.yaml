# The text-motion evaluator for the smoke experiment: small.
defaults:
  - evaluator
  - _self_
net:
  word_size: 16
  text_units: 16
  conv_channels: 16
  motion_units: 16
  embedding: 32
