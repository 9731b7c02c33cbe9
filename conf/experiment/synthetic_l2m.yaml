# @package _global_
# Language to motion on the small synthetic corpus, sized for a 2-core CPU: a smaller decoder than
# the paper's 3 x 400 (the layer-normalised GRU runs step by step), two offsets per annotation, and
# the remedies that made the generated motion follow its sentence (docs/ "Language to motion: what
# was wrong"): no previous-step input, a duration head and the progress input, steps of 10 frames,
# 20 components; and the beta-NLL weighting of the surrogate loss (docs/experiments.md "Levers": beta 0.5 gave
# the mixture's means back the gradient its broad scales took). `experiment=paper_l2m` keeps the
# paper's model.
defaults:
  - override /task: l2m
  - override /data: synthetic
  - override /trainer: cpu

data:
  preset: small
  batch_size: 64
  bucket_by_length: true
  train_offsets: [0, 5]
trainer:
  max_epochs: 10
  gradient_clip_val: 25
model:
  net:
    decoder_layers: 2
    decoder_units: 128
    components: 20
    reduction: 10
    feed_previous: false
    duration_head: true
    progress_input: true
  beta_nll: 0.5
  generation:
    samples: 8
    max_length: 150
    end: duration
roundtrip:
  every_n_epochs: 5
  max_sentences: 32
