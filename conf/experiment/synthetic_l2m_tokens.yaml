# @package _global_
# Language to motion over motion tokens on the small synthetic corpus, with the root block (the
# tokenizer's data, so that generated motions travel); needs model.tokenizer_ckpt=<a run of
# experiment=synthetic_tokenizer>, and its round trip a describer that reads the root block
# (roundtrip.m2l_ckpt=<a run of experiment=synthetic_root_m2l>).
defaults:
  - override /task: l2m_tokens
  - override /data: synthetic
  - override /trainer: cpu

data:
  preset: small
  batch_size: 64
  bucket_by_length: true
  root_features: true
  train_offsets: [0, 5]
  step_clauses: true      # each step of the motions of several steps with its clause (none in `small`): over three seeds of small_steps steps in order 58.7 -> 75.4 % (seen), 60.5 -> 74.5 % (held-out), judge 84.3 -> 90.4 %, all up on each seed (docs/steps.md)
model:
  generation:
    top_p: 0.8            # nucleus 0.9 -> 0.8 on six seeds' checkpoints: speed 13 of 15 on six (five), kinds >= 95 % on five (four), the five ranks keep the kind 86.6 -> 88.2 % (docs/experiments.md)
    repeat_penalty: 2.0   # the decoder repeats its last code more than the recordings do; 0 -> 2 on three seeds: all W judged right 79.5 -> 83.6 %, all W keep the kind 86.9 -> 89.0 % (both up on all three), counts 65.3 -> 70.7 %, kinds 96.9 -> 96.4 % (docs/experiments.md)
    spread_draw: 0.13     # with the tokenizer's spread, ranks 2-5 draw their amplitude (log std 0.13: the head's miss on train, 0.126; recordings of a kind, 0.136): the W ranks' spread 0.11 -> 0.21, all W judged right -3 points, rank 1 unchanged (docs/steps.md)
  token_noise: 0.2        # T2M-GPT's corruption of the teacher-forced codes: kinds 92.5 -> 97.7 % (seed 7: 91.5 -> 98.1 %; docs/experiments.md)
  net:
    progress_input: true  # with count_input: counts 31.7 -> 38.0 % over four seeds (3 of 4 up), speed 11.25 -> 12.0 kinds (docs/experiments.md)
    count_input: true     # (read by a cycle counter whose rules were fit per kind later: 40.3 -> 43.3 %)
    span_input: true      # the count's phase over the action alone: counts 43.3 -> 64.3 % over four seeds (all four up), directions -2.5 points
    pace_input: true      # where no count is named, that phase at the motion's own period: speed 11.75 -> 13.0 kinds over four seeds (all four 13), sides -5.6, kinds -1.8 points
trainer:
  max_epochs: 15
callbacks:
  model_checkpoint:
    monitor: val/token_loss  # the token decoder's loss: the heads' squared errors rise after epoch 5 and would pick an early decoder
roundtrip:
  every_n_epochs: 5
  max_sentences: 32
