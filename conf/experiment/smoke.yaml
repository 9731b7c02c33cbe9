# @package _global_
# CI smoke training on the tiny synthetic corpus: a few batches, both directions (task=m2l|l2m):
#   m2l-train experiment=smoke
#   m2l-train experiment=smoke task=l2m roundtrip.m2l_ckpt=<an m2l checkpoint>
defaults:
  - override /data: synthetic
  - override /model: ${task}_smoke
  - override /logger: csv

data:
  preset: tiny
  batch_size: 16
  eval_batch_size: 32
trainer:
  max_epochs: 2
  limit_train_batches: 4
  limit_val_batches: 2
  num_sanity_val_steps: 0
  log_every_n_steps: 1
