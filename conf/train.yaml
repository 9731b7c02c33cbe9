# m2l-train: the primary config (placeholder until the training app lands; data and paths compose).
defaults:
  - _self_
  - data: synthetic
  - paths: default
