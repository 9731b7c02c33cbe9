# Language to motion (paper section 4.3, table 1). Sizes are the paper's.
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
optim:                    # NAdam; the paper clips gradients at 25 (trainer.gradient_clip_val)
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 0.0
loss: surrogate           # surrogate (the paper's L~) | exact (log-sum-exp likelihood of the mixture)
generation:
  width: 5                # beam width W: 5 ranked motions
  samples: 10             # candidate frames sampled per hypothesis and step, S
  max_length: 300         # steps at 10 Hz (30 s)
  seed: 0
roundtrip_m2l_ckpt: ${roundtrip.m2l_ckpt}
roundtrip_every_n_epochs: ${roundtrip.every_n_epochs}
roundtrip_max_sentences: ${roundtrip.max_sentences}
