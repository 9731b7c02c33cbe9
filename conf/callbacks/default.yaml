# Checkpoints on the validation loss (always logged) plus last.ckpt for resuming.
model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: "epoch_{epoch:03d}"
  monitor: val/loss
  mode: min
  save_top_k: 1
  save_last: true
  auto_insert_metric_name: false
lr_monitor:                # needs a logger: with logger=none use callbacks=no_logger
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
