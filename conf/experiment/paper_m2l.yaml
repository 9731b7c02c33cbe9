# @package _global_
# Motion to language exactly as the paper's table 1, on the KIT-ML release 2016-10-10:
#   m2l-train experiment=paper_m2l data.path=/data/2016-10-10.zip
defaults:
  - override /task: m2l
  - override /data: kitml
  - override /model: m2l

data:
  pad_to: dataset          # the paper pads every motion to the corpus's longest (300 steps)
  batch_size: 128
trainer:
  max_epochs: 100
  gradient_clip_val: null  # no clipping for motion to language
model:
  net: {encoder_layers: 2, encoder_units: 64, decoder_layers: 2, decoder_units: 128, embedding_size: 64, dropout: 0.4}
  optim: {lr: 1.0e-3}
  decoding: {width: 5, length_penalty: 0.0}
