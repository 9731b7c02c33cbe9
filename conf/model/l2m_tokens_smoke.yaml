# Language to motion over tokens for the smoke experiment: small and short.
defaults:
  - l2m_tokens
  - _self_
net:
  decoder_units: 64
generation:
  max_length: 12
