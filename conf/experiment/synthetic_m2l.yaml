# @package _global_
# Motion to language on the small synthetic corpus, sized for a 2-core CPU (minutes).
defaults:
  - override /task: m2l
  - override /data: synthetic
  - override /trainer: cpu

data:
  preset: small
  batch_size: 128
  bucket_by_length: true
trainer:
  max_epochs: 4          # epochs 0-3: the validation loss is lowest at epoch 3 (of 0-7) on `small`, then rises
model:
  bleu_every_n_epochs: 4
  decoding:
    max_length: 24
    length_penalty: 0.6   # GNMT alpha: chosen by validation BLEU-1 (docs/experiments.md "Decoding levers"; the paper: 0)
