# @package _global_
# The grid of hparams_search=paper_grid for language to motion: each hyperparameter of the paper's
# table 1 with its paper value and neighbours. The full grid is 2*3*2*3*3*3*3*2*3*3 = 17,496 jobs,
# so pin what you do not sweep, on the command line: `grid.decoder_layers=3` keeps one value,
# `grid.components=[10,20]` sweeps those values.
grid:
  encoder_layers: [1, 2]
  encoder_units: [32, 64, 128]         # per direction (the paper: 2 x 64)
  decoder_layers: [2, 3]
  decoder_units: [128, 256, 400]
  embedding_size: [32, 64, 128]
  dropout: [0.0, 0.1, 0.2]
  lr: [3.0e-4, 1.0e-3, 3.0e-3]
  batch_size: [64, 128]
  gradient_clip_val: [10, 25, 50]       # the paper: 25
  components: [10, 20, 30]              # the paper: 20
hydra:
  sweeper:
    params:
      model.net.encoder_layers: ${sweep_values:${grid.encoder_layers}}
      model.net.encoder_units: ${sweep_values:${grid.encoder_units}}
      model.net.decoder_layers: ${sweep_values:${grid.decoder_layers}}
      model.net.decoder_units: ${sweep_values:${grid.decoder_units}}
      model.net.embedding_size: ${sweep_values:${grid.embedding_size}}
      model.net.dropout: ${sweep_values:${grid.dropout}}
      model.optim.lr: ${sweep_values:${grid.lr}}
      data.batch_size: ${sweep_values:${grid.batch_size}}
      trainer.gradient_clip_val: ${sweep_values:${grid.gradient_clip_val}}
      model.net.components: ${sweep_values:${grid.components}}
