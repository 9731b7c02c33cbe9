# m2l-eval: decode the chosen splits with a checkpoint and write the paper's tables.
#   m2l-eval ckpt_path=outputs/train/m2l/runs/<run>/checkpoints/last.ckpt
defaults:
  - _self_
  - paths: default

ckpt_path: ???           # a checkpoint of m2l-train, or a run folder (its best checkpoint by val/loss)
splits: [train, test]
batch_size: 64
device: auto             # auto | cpu | cuda
max_sentences: null      # language to motion: sentences per split (null: all)
roundtrip:
  m2l_ckpt: null         # language to motion: the frozen motion-to-language checkpoint (or run folder)
generation:              # language to motion; null: the checkpoint's own settings
  width: null
  samples: null
  max_length: null
  seed: null
  temperature: null
  length_normalised: null
  end: null
  sigma_scale: null
  shared_noise: null
  strategy: null         # the token model: beam | sample, and its sampling settings
  top_k: null
  top_p: null
  repeat_penalty: null
  min_length: null
  length_penalty: null
  steps: null            # the token model: sentence | clauses (a sentence of several steps written a clause at a time)
  step_blend: null
  step_join: null
  step_rests: null
  step_still: null
  step_hold: null        # the token model, a clause at a time: each step's holds longer than this many frames shortened
  step_hold_speed: null
  rank: null             # the token model: score | consensus (the motion nearest to the others first)
  candidates: null       # the token model, rank=consensus: motions drawn per input, the W nearest to the others kept
  spread_draw: null      # the token model with a spread tokenizer: std of each motion's drawn log amplitude factor
decoding:                # motion to language; null: the checkpoint's own settings
  width: null
  max_length: null
  length_penalty: null
  steps: null             # segments (a describer with a step head: a step at a time) | whole
protocol:                # language to motion: the field's protocol (R-precision, FID, ...; protocol.json)
  evaluator: null        # a text-motion evaluator checkpoint or run folder (m2l-train experiment=synthetic_evaluator),
                         # or Guo et al.'s published finest.tar (or its folder) for the literature's numbers
  word_vectors: null     # with the published evaluator: the folder of our_vab_data.npy and our_vab_words.txt
  split: test            # its sentences (must be among `splits`)
  repeats: 20            # each measure repeated, mean and 95 % interval
  mm_sentences: 32       # MultiModality: sentences ...
  mm_generations: 20     # ... and generations of each
bootstrap:               # motion to language: intervals of rank-1 BLEU and its ratio to the nearest neighbour; a tokenizer: of its reconstructions' BLEU ratio
  resamples: 1000        # resamples of the split's motions (percentile bootstrap)
  level: 0.95
  seed: 0
data:                    # overrides of the checkpoint's data config (null: keep), e.g. a moved release
  path: null
  data_root: null
  cache_dir: null
  on_error: null
  preset: null           # a tokenizer only: a fresh sample of the synthetic generator, every split unseen
  seed: null             # (e.g. data.preset=kit data.seed=1 splits=[train,val,test]: ~2,900 motions)

hydra:
  run:
    dir: ${paths.output_root}/eval/runs/${now:%Y-%m-%d_%H-%M-%S.%f}
  job:
    chdir: false
