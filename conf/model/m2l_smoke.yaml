# Motion to language for the smoke experiment: the paper's sizes, short decoding.
defaults:
  - m2l
  - _self_
decoding:
  max_length: 12
