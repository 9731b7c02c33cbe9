# Language to motion over motion tokens. The sentence encoder's sizes are the paper's (table 1);
# the decoder is motion to language's, with the tokenizer's codes as its vocabulary.
defaults:
  - /decoding@generation: tokens   # the schema and defaults: TokenGenerationConfig (decoding/config.py)
  - _self_
_target_: m2l_l2m.lit.l2m_tokens_module.L2MTokensModule
_convert_: all
tokenizer_ckpt: ???       # a tokenizer checkpoint or run folder (m2l-train experiment=synthetic_tokenizer)
net:
  encoder_layers: 2
  encoder_units: 64       # per direction, layer-normalised
  embedding_size: 64
  encoder_dropout: 0.1
  decoder_layers: 2
  decoder_units: 256
  token_embedding_size: 64
  decoder_dropout: 0.2
  attention: false        # true: the decoder's output also reads the attended words
  attention_kind: luong   # luong | bahdanau
  posture_units: 256      # the posture and duration heads' hidden layer
  duration_head: true     # predict the motion's log count of codes from the sentence (for generation.end=duration)
  progress_input: false   # true: each decoder step reads t / N and (N - t) / N, N the motion's codes (the recording's, or the duration head's)
  count_input: false      # true: ... and the phase of the count the sentence names ("three times") over N (needs progress_input)
  span_input: false       # true: ... that phase over the action alone (the recording's moving codes; in generation a head's share of N at rest before and after; needs count_input)
  pace_input: false       # true: where the sentence names no count, that phase runs at the motion's own period (the recording's, measured; in generation a pace head's; needs span_input)
  word_vectors: null      # glove-6b-50d: the sentence encoder reads pretrained word vectors (a word the corpus never wrote keeps its meaning); null: learned
  word_vectors_mode: frozen  # frozen | fine_tuned (the training words' vectors trained) | hybrid (+ a learned part)
  word_vectors_dropout: 0.05  # hybrid: the share of training words read without their learned part in training
  word_dropout: 0.0  # the share of a training sentence's words the encoder reads as UNK (word dropout)
  hide_counts: false  # the encoder reads the count's words ("three" of "three times", "twice") as UNK: the count reaches the decoder by count_input alone
  count_heads: false  # the posture, duration, rest and pace heads also read the count the count input reads (log(1 + n), named or not)
  count_word_dropout: 0.0  # in training, the share of sentences whose count words the encoder reads as UNK (the count then reaches the decoder by count_input alone)
  word_vectors_limit: 200000  # the vectors' most frequent words added to the input vocabulary
optim:
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 0.0
token_noise: 0.0          # share of teacher-forced input tokens replaced by random codes (T2M-GPT)
head_weight: 1.0         # the posture and duration heads' squared errors beside the token cross entropy
word_lexicon: wordnet     # a word outside the training words is read as the training word WordNet puts nearest (data/lexicon.py): the paraphrase set 26-34 -> 51-57 % over three seeds of the token model, KIT-ML captions 0.35-0.52 -> 0.54-0.59 (docs/language.md); null: as it is (UNK, or its vector)
