# @package _global_
# The motion tokenizer on the small synthetic corpus with the root block (so that generated motions
# travel), sized for a 2-core CPU.
defaults:
  - override /task: tokenizer
  - override /data: synthetic
  - override /trainer: cpu

data:
  preset: small
  batch_size: 64
  bucket_by_length: true
  root_features: true
  train_offsets: [0, 3, 6]   # three of the ten 10 Hz phases of each 100 Hz recording
  val_views: [annotations]
model:
  net:
    codes: 512        # T2M-GPT's size. Against 256, three seeds: the token model's directions where named 94.7 % on each (256: 88.2-93.3), speed 13 of 15 on two (256: none), the judge -1.1 points (docs/experiments.md)
    root_gate: true   # a still root stays still: the judge on the test reconstructions 76.3 -> 93.5 %, on the token model's motions 75.6 -> 93.0 % (docs/experiments.md)
    spread: true      # each motion's spread beside its posture: the codes keep a gait's own amplitude; steps in order and single actions over their targets on three seeds of small_steps (docs/steps.md)
trainer:
  max_epochs: 20      # as every measurement of the spread (docs/steps.md); 10 before it
callbacks:
  tsne: null
  generated_motions: null
