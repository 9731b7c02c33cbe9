# Language to motion (paper section 4.3, table 1). Sizes are the paper's. The round trip's settings
# come from the `roundtrip` group (conf/train.yaml); options measured without a gain were retired
# (docs/models.md "Retired options").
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
optim:                    # NAdam; the paper clips gradients at 25 (trainer.gradient_clip_val)
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 0.0
beta_nll: 0.0             # > 0: each joint dimension's training loss times sigma^(2 beta), no gradient through it (beta-NLL)
generation:
  width: 5                # beam width W: 5 ranked motions
  samples: 10             # candidate frames sampled per hypothesis and step, S
  max_length: 300         # steps at 10 Hz (30 s)
  seed: 0
  temperature: 1.0        # of the mixture at generation: < 1 sharpens (weights^(1/t), scales * t)
  sigma_scale: 1.0        # multiplies the Gaussians' scales alone at generation (the component draw unchanged)
  shared_noise: false     # one normal per joint and step, shared by the step's r frames (no jitter inside a step)
  length_normalised: false   # rank the W motions by log likelihood per frame (true) or in total (the paper)
  end: flag               # flag: each candidate draws its own flag | flag_per_hypothesis: one draw per hypothesis | duration
