# @package _global_
# The protocol's text-motion evaluator on the small synthetic corpus, over the paper's 44 joint
# angles (no root block), so that it judges both language-to-motion models: a generator's root block
# is left out when it is judged. The best checkpoint is the one that retrieves best (validation R@3).
defaults:
  - override /task: evaluator
  - override /data: synthetic
  - override /trainer: cpu

data:
  preset: small
  batch_size: 64
  bucket_by_length: true
  train_offsets: [0, 5]
  val_views: [annotations]
trainer:
  max_epochs: 6             # validation loss is lowest at epoch 4 of 12 and R@3 stops rising (docs/experiments.md)
callbacks:
  model_checkpoint:
    monitor: val/r_precision_top3
    mode: max
  tsne: null
  generated_motions: null
