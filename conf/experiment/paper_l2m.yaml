# @package _global_
# Language to motion exactly as the paper's table 1, on the KIT-ML release 2016-10-10:
#   m2l-train experiment=paper_l2m data.path=/data/2016-10-10.zip roundtrip.m2l_ckpt=<paper_m2l run>/checkpoints/last.ckpt
defaults:
  - override /task: l2m
  - override /data: kitml
  - override /model: l2m

data:
  pad_to: dataset
  batch_size: 128
trainer:
  max_epochs: 100
  gradient_clip_val: 25
model:
  net: {encoder_layers: 2, encoder_units: 64, decoder_layers: 3, decoder_units: 400, embedding_size: 64,
        dropout: 0.1, components: 20}
  optim: {lr: 1.0e-3}
  loss: surrogate
  generation: {width: 5, max_length: 300}
