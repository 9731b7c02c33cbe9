# The text-motion evaluator (after Guo et al. 2022), sized for a 2-core CPU; 512-d embeddings as theirs.
_target_: m2l_l2m.lit.evaluator_module.EvaluatorModule
_convert_: all
net:
  word_size: 128          # word embeddings (Guo et al.: 300-d GloVe vectors)
  text_units: 256         # text BiGRU, per direction (Guo et al.: 512)
  conv_channels: 256      # two strided convolutions, x4 in time (Guo et al.: 512)
  motion_units: 256       # motion BiGRU, per direction (Guo et al.: 1024)
  embedding: 512
  dropout: 0.2
  temperature: 0.07       # symmetric InfoNCE (Guo et al.: a margin loss on distances)
  word_vectors: null      # glove-6b-50d: the text encoder reads pretrained word vectors (Guo et al.: GloVe 300-d); null: learned
  word_vectors_mode: frozen  # frozen | fine_tuned (the training words' vectors trained) | hybrid (+ a learned part)
  word_vectors_dropout: 0.05  # hybrid: the share of training words read without their learned part in training
  word_vectors_limit: 200000
optim:
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 0.0
