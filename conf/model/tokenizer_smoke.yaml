# The motion tokenizer for the smoke experiment: small.
defaults:
  - tokenizer
  - _self_
net:
  codes: 32
  code_size: 16
  width: 32
