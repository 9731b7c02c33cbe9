# @package _global_
# The grid of hparams_search=paper_grid for motion to language: each hyperparameter of the paper's
# table 1 with its paper value (second of three, or as marked) and neighbours.
# `grid.axes` chooses the swept axes (default dropout x lr: 9 jobs); the others keep the value the
# experiment gives them. `grid.axes=all` sweeps all nine: 2*3*2*3*3*3*3*2*2 = 3,888 jobs.
# Other values for an axis: `grid.dropout=[0.3,0.5]`; one more axis: `grid.axes=[dropout,lr,decoder_units]`.
grid:
  axes: [dropout, lr]   # the axes swept; `all` for the whole grid; the others keep the config's value
  encoder_layers: [1, 2]   # the paper: 2
  encoder_units: [32, 64, 128]   # per direction (the paper: 2 x 64)
  decoder_layers: [1, 2]   # the paper: 2
  decoder_units: [64, 128, 256]
  embedding_size: [32, 64, 128]
  dropout: [0.2, 0.4, 0.6]
  lr: [3.0e-4, 1.0e-3, 3.0e-3]
  batch_size: [64, 128]   # the paper: 128
  gradient_clip_val: [null, 25]   # the paper: no clipping (null)
hydra:
  sweeper:
    params:
      model.net.encoder_layers: ${grid_axis:encoder_layers,${grid.axes},${grid.encoder_layers},${model.net.encoder_layers}}
      model.net.encoder_units: ${grid_axis:encoder_units,${grid.axes},${grid.encoder_units},${model.net.encoder_units}}
      model.net.decoder_layers: ${grid_axis:decoder_layers,${grid.axes},${grid.decoder_layers},${model.net.decoder_layers}}
      model.net.decoder_units: ${grid_axis:decoder_units,${grid.axes},${grid.decoder_units},${model.net.decoder_units}}
      model.net.embedding_size: ${grid_axis:embedding_size,${grid.axes},${grid.embedding_size},${model.net.embedding_size}}
      model.net.dropout: ${grid_axis:dropout,${grid.axes},${grid.dropout},${model.net.dropout}}
      model.optim.lr: ${grid_axis:lr,${grid.axes},${grid.lr},${model.optim.lr}}
      data.batch_size: ${grid_axis:batch_size,${grid.axes},${grid.batch_size},${data.batch_size}}
      trainer.gradient_clip_val: ${grid_axis:gradient_clip_val,${grid.axes},${grid.gradient_clip_val},${trainer.gradient_clip_val}}
