# Language to motion (paper section 4.3, table 1). Sizes are the paper's. The round trip's settings
# come from the `roundtrip` group (conf/train.yaml); options measured without a gain were retired
# (docs/models.md "Retired options").
defaults:
  - /decoding@generation: mixture   # the schema and defaults: MotionGenerationConfig (decoding/config.py)
  - _self_
_target_: m2l_l2m.lit.l2m_module.L2MModule
_convert_: all
net:
  encoder_layers: 2
  encoder_units: 64       # per direction: 2 x 64, layer-normalised
  decoder_layers: 3
  decoder_units: 400      # layer-normalised
  embedding_size: 64
  dropout: 0.1
  components: 20          # mixture components K
  min_scale: 1.0e-3       # floor of the Gaussian scales (z-score units)
  # remedies for exposure bias (docs/experiments.md "Language to motion: what was wrong"); these values are the paper's model
  reduction: 1            # r frames per decoder step (Tacotron); motion lengths become multiples of r
  feed_previous: true     # false: the decoder never reads its previous step, only c (and the progress input)
  duration_head: false    # predict the motion's log length from the sentence context (for generation.end=duration)
  progress_input: false   # feed the decoder t/L and (L-t)/L: L the true length (training) or the predicted one
  word_vectors: null      # glove-6b-50d: the sentence encoder reads pretrained word vectors (a word the corpus never wrote keeps its meaning); null: learned
  word_vectors_mode: frozen  # frozen | fine_tuned (the training words' vectors trained) | hybrid (+ a learned part)
  word_vectors_dropout: 0.05  # hybrid: the share of training words read without their learned part in training
  word_dropout: 0.0  # the share of a training sentence's words the encoder reads as UNK (word dropout)
  word_vectors_limit: 200000  # the vectors' most frequent words added to the input vocabulary
optim:                    # NAdam; the paper clips gradients at 25 (trainer.gradient_clip_val)
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 0.0
beta_nll: 0.0             # > 0: each joint dimension's training loss times sigma^(2 beta), no gradient through it (beta-NLL)
word_lexicon: wordnet     # a word outside the training words is read as the training word WordNet puts nearest (data/lexicon.py): the paraphrase set 26-34 -> 51-57 % over three seeds of the token model, KIT-ML captions 0.35-0.52 -> 0.54-0.59 (docs/language.md); null: as it is (UNK, or its vector)
