# Motion to language (paper section 4.2, table 1). Sizes are the paper's.
defaults:
  - /decoding@decoding: description   # the schema and defaults: DescriptionConfig (decoding/config.py)
  - _self_
_target_: m2l_l2m.lit.m2l_module.M2LModule
_convert_: all
net:
  encoder_layers: 2
  encoder_units: 64       # per direction: 2 x 64
  decoder_layers: 2
  decoder_units: 128
  embedding_size: 64
  dropout: 0.4
  attention: false        # true: the decoder attends over the encoder's per-step outputs (not in the paper)
  attention_kind: luong   # luong (multiplicative) | bahdanau (additive)
  input_feeding: false    # true (needs attention): each step also reads the step before's attended outputs (Luong et al. 2015)
  coverage: false         # true (needs attention): the output also reads how much of what it attends to the words before looked at, and how much of the motion is still unlooked at (models/coverage.py)
  step_head: false        # true: a head on the encoder's outputs reads the motion's steps (trained on the synthetic meta's kinds and spans), and a motion it cuts is described a step at a time (decoding.steps=segments; models/step_heads.py)
  step_head_input: both   # both (the describer's encoder outputs beside a BiGRU of the head's own over the frames) | encoder (the encoder's outputs alone; the dataclass default) | frames (its own BiGRU alone) | windows (both, and each frame's window statistics over 1.1 s: models/window_statistics.py)
  step_head_target: kinds_starts  # with step_head: kinds_starts (each frame's step kind and a logit that a step starts there; cut where the best segmentation into runs of one kind changes kind, a cut gaining its start logit: models/step_kinds_starts.py) | kinds (the kinds alone: models/step_kinds.py) | starts (the start logit alone; the dataclass default, as older checkpoints load)
  step_kind_balance: true   # with a kind head (the default: kinds_starts): its loss is the mean over the batch's kinds of each kind's mean over its frames, so short steps weigh as much as long ones
  step_kind_context: false  # true (needs a kind head): the decoder's context also reads the head's kind probabilities, averaged over the motion or piece (models/kind_context.py)
  word_vectors: null      # glove-6b-50d: the decoder's word embedding reads pretrained word vectors (its vocabulary stays the training words); null: learned
  word_vectors_mode: frozen  # frozen | fine_tuned (the words' vectors trained) | hybrid (+ a learned part)
  word_vectors_dropout: 0.05  # hybrid: the share of words read without their learned part in training
  word_vectors_limit: 200000  # the vectors' most frequent words searched for the vocabulary's
optim:                    # NAdam (Adam with Nesterov momentum)
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 0.0
bleu_every_n_epochs: 1    # validation beam decoding + BLEU every N epochs (and at the last)
log_examples: 8           # motions with their ranked descriptions in the examples table
step_weight: 1.0          # with net.step_head: the weight of its loss beside the words' cross entropy
