# The motion tokenizer (a 1-D convolutional VQ-VAE after T2M-GPT), sized for a 2-core CPU.
_target_: m2l_l2m.lit.tokenizer_module.TokenizerModule
_convert_: all
net:
  codes: 256              # codebook size K (T2M-GPT: 512)
  code_size: 64           # D (T2M-GPT: 512)
  width: 128              # convolution channels (T2M-GPT: 512)
  levels: 1               # down-sampling x 2**levels: x2 at 10 Hz is a code per 0.2 s, as T2M-GPT's x4 at 20 Hz
  depth: 2                # residual blocks per level, dilations 1, 3
  decay: 0.99             # EMA of the codebook
  commitment: 0.02        # weight of the commitment loss (T2M-GPT)
  dead_after: 20          # training steps without a use before a code is reset to a random encoder output
  root_gate: false        # the decoder also says whether the root moves at all; a still root stays exactly still (needs the root block)
  spread: false           # each motion's spread per feature travels beside its codes, as the posture does (docs/steps.md)
optim:
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 0.0
  schedule: null          # or cosine: the learning rate falls to 0 along a half cosine over the run
velocity_weight: 0.5      # smooth-L1 of frame differences beside that of the frames (T2M-GPT)
root_gate_weight: 0.1     # weight of the root gate's cross entropy (with net.root_gate)
